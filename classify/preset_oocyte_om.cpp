#include "classify/preset_oocyte_om.hpp"

namespace mrnav::classify {

json::Json oocyte_om_pipeline_json() {
  // The threshold 0.12 of the white background: 10 noise sigmas of an 8-bit
  // camera at sigma 0.01, and below half the attenuation of an oocyte's
  // bright pole (about 0.3), so a cell is segmented whole.
  return json::parse_text(R"({
    "pipeline": "oocyte-om", "version": 1,
    "nodes": [
      {"name": "frame", "op": "input"},
      {"name": "segment", "op": "calibrated_threshold", "inputs": {"image": "frame"},
       "params": {"value": 0.12, "roi": "tube", "margin_px": 8}},
      {"name": "objects", "op": "connected_components", "inputs": {"mask": "segment"},
       "params": {"connectivity": 8, "min_voxels": 20}},
      {"name": "features", "op": "features", "inputs": {"objects": "objects", "image": "frame"},
       "params": {"features": ["size_half_roi", "roundness"], "scales": {"roundness": 18.0}}},
      {"name": "classify", "op": "svm", "inputs": {"features": "features"}, "params": {"classes": {"viable": 1, "defect": 0}}}
    ]})",
                          "preset oocyte-om");
}

SvmParameters oocyte_om_svm_parameters() {
  SvmParameters p;
  p.kernel = SvmKernel::kRbf;
  p.C = 0.5;
  p.gamma = 1.0;
  p.range_scaling = false;
  return p;
}

}  // namespace mrnav::classify
