#pragma once
// A navigation scenario (`mrnav simulate [SCENARIO.json]`): the world the
// capsules move in (sim::World), the navigator (control::NavigatorConfig), the
// simulated scanner and the localiser set-up. One strict JSON object; every
// key is documented in docs/navigation.md. With no file, the thesis parcours
// (examples/scenarios/parcours.json, built into the binary).

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "control/navigator_config.hpp"
#include "core/json.hpp"
#include "sim/world.hpp"

namespace mrnav::tools {

struct ScannerSettings {
  double b0_T = 3.0;
  double snr = 40.0;                 // magnitude SNR of water (0: no noise)
  std::size_t motion_segments = 4;   // windows the acquisition is split into for moving capsules
  double field_grid_mm = 4.0;        // the phantom's susceptibility field grid
  int spins_per_voxel = 2;           // in plane, per axis
  int spins_per_slice = 3;
  double reconstruction_s = 0.0;     // frame delay after the last line
  bool translation_kernel = false;   // sim::FastOptions::translation_kernel
  std::uint64_t seed = 1;
};

struct LocalizerSettings {
  // "model": every segmented candidate is fitted by the capsule's artifact model under the loop's
  // sequence (sim/artifact_fit.hpp); "svm": the classifier's class and centroid less its bias.
  std::string method = "model";
  // "calibrate": train on frames of this world with the capsules at random places (sim::calibration_frames)
  // before the run; "builtin": mrnav's default capsule model; otherwise a model file (mrnav train).
  std::string model = "calibrate";
  std::size_t calibration_frames = 40;
  int roi_margin_voxels = 2;     // the fluid region, eroded: walls and what lies beyond are left out
  // Frames of the empty phantom averaged into the background reference subtracted from every frame
  // before localisation (0: no background subtraction).
  std::size_t reference_frames = 4;
  double match_radius_m = 20e-3; // calibration hits
};

struct OutputSettings {
  bool frames = true;  // frames/NNNN.png with the overlays
  bool dicom = true;   // dicom/: the frames as a dynamic series
};

struct Scenario {
  std::string name, description;
  sim::World world;
  control::NavigatorConfig navigator;
  ScannerSettings scanner;
  LocalizerSettings localizer;
  OutputSettings outputs;
};

// Strict (unknown keys are errors) and checked before anything runs: waypoints outside the fluid
// or inside an obstacle, a capsule the largest gradient cannot move, a target that does not exist.
// Errors are mrnav::Error(kInvalidInput) naming `where` and the key.
Scenario read_scenario(const json::Json& j, const std::string& where);
Scenario read_scenario_file(const std::filesystem::path& path);
Scenario default_scenario();
std::string_view default_scenario_text();  // examples/scenarios/parcours.json as built in
json::Json scenario_to_json(const Scenario& s);

}  // namespace mrnav::tools
