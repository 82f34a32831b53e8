#pragma once
// A registration profile: the detector union and descriptor that
// `mrnav register-study` selected, as a JSON file that `mrnav register
// --profile NAME|FILE` reads. Named profiles live in $MRNAV_PROFILE_DIR
// (default ~/.config/mrnav/profiles) as NAME.json.
//   {"profile": "NAME", "detectors": ["hessian-laplace", "mser"], "descriptor": "sift",
//    "study": {...free-form summary, not read back...}}

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace mrnav::tools {

struct RegisterProfile {
  std::string name;
  std::vector<std::string> detectors;
  std::string descriptor = "sift";
};

std::filesystem::path profile_directory();
// NAME.json in profile_directory(), or `name_or_file` itself when it names an existing
// file. Throws kNotFound (listing where it looked) or kInvalidInput (bad content).
RegisterProfile load_profile(const std::string& name_or_file);
nlohmann::json profile_json(const RegisterProfile& profile, const nlohmann::json& study_summary);

}  // namespace mrnav::tools
