#include "classify/preset_cnt_sem.hpp"

namespace mrnav::classify {

json::Json cnt_sem_pipeline_json() {
  // sigma 1.5 px: a thin tube at 800x (1-2.5 px) keeps about half its peak
  // while the shot noise drops 5x. min_contrast_sigmas 5: Kapur's split on a
  // unimodal substrate histogram lies at 2-3 sigma and would segment noise;
  // 5 robust sigmas of the smoothed substrate are crossed by ~1e-7 of its
  // pixels (but Poisson noise at 2 electrons per pixel is skewed, and single
  // specks pass). Objects below 20 px or 0.2 um^2 are noise or dust: a CNT of
  // 10 um x 150 nm covers >= 150 px at 800x and 1.5 um^2.
  return json::parse_text(R"({
    "pipeline": "cnt-sem", "version": 1,
    "nodes": [
      {"name": "frame", "op": "input"},
      {"name": "smooth", "op": "gaussian", "inputs": {"image": "frame"}, "params": {"sigma_voxels": 1.5}},
      {"name": "segment", "op": "threshold", "inputs": {"image": "smooth"},
       "params": {"method": "kapur", "bins": 256, "foreground": "above", "min_contrast_sigmas": 4.0}},
      {"name": "filled", "op": "fill_holes", "inputs": {"mask": "segment"}, "params": {"connectivity": 8}},
      {"name": "objects", "op": "connected_components", "inputs": {"mask": "filled"},
       "params": {"connectivity": 8, "min_voxels": 20, "min_volume_mm3": 2e-7}},
      {"name": "features", "op": "features", "inputs": {"objects": "objects", "image": "frame"},
       "params": {"features": ["pc_e", "projected_size_mm", "width_excess"]}},
      {"name": "classify", "op": "svm", "inputs": {"features": "features"}, "params": {"classes": {"cnt": 1, "debris": 0}}}
    ]})",
                          "preset cnt-sem");
}

}  // namespace mrnav::classify
