#pragma once
// The cnt-sem preset (thesis 6.1.2): carbon nanotubes against debris in SEM
// frames. Gaussian low-pass in pixels (the noise is per pixel, the pixel
// size follows the magnification), the class-entropy threshold (Kapur) kept
// between a noise floor (bare substrate stays background) and a ceiling (faint
// thin tubes stay foreground beside bright debris), hole filling, 8-connected
// objects, PC_E, the projected size P_A = k sqrt(n) / M and width_excess
// (not in the thesis: axial_width.hpp) into an RBF SVM. The pixel size must be the object-plane one (the SEM TIFF's):
// then P_A = sqrt(area) and the features node's magnification stays 1.

#include <cstddef>
#include <string_view>

#include "core/json.hpp"

namespace mrnav::classify {

json::Json cnt_sem_pipeline_json();

// The built-in cnt-sem model (classify/default_cnt_sem_model.json, compiled in).
std::string_view default_cnt_sem_model_text();

}  // namespace mrnav::classify
