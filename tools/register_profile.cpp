#include "tools/register_profile.hpp"

#include <cstdlib>

#include "core/error.hpp"
#include "core/json.hpp"
#include "register/descriptors.hpp"
#include "register/detectors.hpp"

namespace mrnav::tools {
namespace fs = std::filesystem;

fs::path profile_directory() {
  if (const char* d = std::getenv("MRNAV_PROFILE_DIR"); d != nullptr && *d != '\0') return d;
  const char* home = std::getenv("HOME");
  return fs::path(home != nullptr ? home : ".") / ".config" / "mrnav" / "profiles";
}

RegisterProfile load_profile(const std::string& name_or_file) {
  fs::path file = name_or_file;
  if (!fs::is_regular_file(file)) {
    file = profile_directory() / (name_or_file + ".json");
    if (!fs::is_regular_file(file))
      throw Error(ErrorCode::kNotFound, "--profile " + name_or_file + ": neither a file nor " + file.string() +
                                            " (named profiles: $MRNAV_PROFILE_DIR or ~/.config/mrnav/profiles; `mrnav register-study --install`)");
  }
  const json::Json j = json::parse_file(file);
  json::ObjectReader r(j, file.string());
  RegisterProfile p;
  p.name = r.required<std::string>("profile");
  p.detectors = r.required<std::vector<std::string>>("detectors");
  r.optional("descriptor", p.descriptor);
  if (r.has("study")) r.child("study");  // a summary for people, not read back
  r.finish();
  if (p.detectors.empty()) throw Error(ErrorCode::kInvalidInput, file.string() + ": detectors: empty list");
  for (const auto& d : p.detectors) reg::make_detector(d);
  reg::make_descriptor(p.descriptor);
  return p;
}

nlohmann::json profile_json(const RegisterProfile& p, const nlohmann::json& study) {
  return {{"profile", p.name}, {"detectors", p.detectors}, {"descriptor", p.descriptor}, {"study", study}};
}

}  // namespace mrnav::tools
