#pragma once
// The phantom's susceptibility field, kept for the scenes this process has
// seen. It is the same for every FieldModel of one scene (a navigation run
// builds two, the scanner's and the localiser's; a sweep's worker builds them
// for every run), and its FFTs are most of the field stage (issue 28). An
// entry is found only for the same inputs, compared whole (no hash is
// trusted), so a hit returns exactly what the computation would.

#include <cstddef>
#include <functional>
#include <vector>

#include "core/volume.hpp"

namespace mrnav::sim {

// What determines the field: the chi map on its grid, the cells carrying signal (the linear shim
// is fitted over them), B0 and whether the shim is applied.
struct BackgroundFieldInputs {
  Volume<double> chi;
  std::vector<char> has_signal;
  double b0_T = 0.0;
  bool linear_shim = false;
};

// The field for `inputs`: the kept one, or `compute()`'s, then kept (the last few, up to 256 MB).
// Thread-safe; `compute` runs outside the lock.
Volume<double> background_field(BackgroundFieldInputs inputs, const std::function<Volume<double>(const BackgroundFieldInputs&)>& compute);

// How many times this process computed a background field (for tests of the cache).
std::size_t background_field_computations();

}  // namespace mrnav::sim
