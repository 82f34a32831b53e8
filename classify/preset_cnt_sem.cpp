#include "classify/preset_cnt_sem.hpp"

namespace mrnav::classify {

json::Json cnt_sem_pipeline_json() {
  // sigma 1.5 px: a thin tube at 800x (1-2.5 px) keeps about half its peak
  // while the shot noise drops 5x. min_contrast_sigmas 5: Kapur's split on a
  // unimodal substrate histogram lies at 2-3 sigma and would segment noise;
  // 5 robust sigmas of the smoothed substrate are crossed by ~1e-7 of its
  // pixels (but Poisson noise at 2 electrons per pixel is skewed, and single
  // specks pass). max_contrast_sigmas 5: where large bright debris pulls
  // Kapur's split far above the substrate (3 % of the generated frames, up to
  // 10 sigma) a thin tube at 800-900x, its peak cut by the low-pass, fell
  // below it; the split comes back to 5 sigma (chosen on validation seeds 99,
  // 555, 31337, not on the held-out seed 2024; docs/classify.md). Most frames'
  // split lies at 3-4.7 sigma, so the floor decides there. Objects below 20 px
  // or 0.2 um^2 are noise or dust: a CNT of 10 um x 150 nm covers >= 150 px at
  // 800x and 1.5 um^2. Features: PC_E and P_A (thesis) and width_excess
  // (axial_width.hpp), which tells a CNT with material attached from a CNT
  // merged with a particle it touches.
  return json::parse_text(R"({
    "pipeline": "cnt-sem", "version": 1,
    "nodes": [
      {"name": "frame", "op": "input"},
      {"name": "smooth", "op": "gaussian", "inputs": {"image": "frame"}, "params": {"sigma_voxels": 1.5}},
      {"name": "segment", "op": "threshold", "inputs": {"image": "smooth"},
       "params": {"method": "kapur", "bins": 256, "foreground": "above", "min_contrast_sigmas": 4.0, "max_contrast_sigmas": 5.0}},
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
