#include "core/json.hpp"

#include <fstream>
#include <sstream>

namespace mrnav::json {

Json parse_text(std::string_view text, std::string_view where) {
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::exception& e) {  // parse_error, and out_of_range for a number that overflows a double
    throw Error(ErrorCode::kInvalidInput, std::string(where) + ": not valid JSON (" + e.what() + ")");
  }
}

Json parse_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kNotFound, path.string() + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_text(text.str(), path.string());
}

ObjectReader::ObjectReader(const Json& object, std::string where) : object_(object), where_(std::move(where)) {
  if (!object_.is_object()) {
    throw Error(ErrorCode::kInvalidInput, where_ + ": expected a JSON object, got " + object_.type_name());
  }
}

const Json& ObjectReader::child(std::string_view key) {
  const std::string k(key);
  read_keys_.insert(k);
  auto it = object_.find(k);
  if (it == object_.end()) throw Error(ErrorCode::kInvalidInput, where_ + ": missing key \"" + k + "\"");
  return *it;
}

void ObjectReader::finish() const {
  std::string unknown;
  for (const auto& [key, value] : object_.items()) {
    if (read_keys_.count(key) == 0) unknown += (unknown.empty() ? "\"" : ", \"") + key + "\"";
  }
  if (!unknown.empty()) throw Error(ErrorCode::kInvalidInput, where_ + ": unknown key(s) " + unknown);
}

std::string ObjectReader::type_mismatch(const Json& value, const char* what) {
  return std::string("unexpected value ") + value.dump() + " (" + what + ")";
}

}  // namespace mrnav::json
