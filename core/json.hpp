#pragma once
// Strict JSON configs: every key is read into a plain struct field, and a key
// that nobody read is an error naming it (STYLE.md: unknown keys are an
// error, units in key names). This header is the project's adapter to
// nlohmann_json.

#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <string_view>

#include "core/error.hpp"

namespace mrnav::json {

using Json = nlohmann::json;

// Parses a file; errors name the file, line and column.
Json parse_file(const std::filesystem::path& path);
Json parse_text(std::string_view text, std::string_view where);

// Reads one JSON object. `where` names it in errors ("scene.json: bodies[2]").
class ObjectReader {
 public:
  ObjectReader(const Json& object, std::string where);

  bool has(std::string_view key) const { return object_.contains(std::string(key)); }

  // Leaves `value` (its in-class default) untouched when the key is absent.
  template <typename T>
  void optional(std::string_view key, T& value) {
    const std::string k(key);
    read_keys_.insert(k);
    auto it = object_.find(k);
    if (it == object_.end()) return;
    value = convert<T>(*it, k);
  }

  template <typename T>
  T required(std::string_view key) {
    const std::string k(key);
    read_keys_.insert(k);
    auto it = object_.find(k);
    if (it == object_.end()) throw Error(ErrorCode::kInvalidInput, where_ + ": missing key \"" + k + "\"");
    return convert<T>(*it, k);
  }

  // The sub-object at `key` (marked read); for nested readers.
  const Json& child(std::string_view key);
  std::string child_where(std::string_view key) const { return where_ + "." + std::string(key); }

  // Throws if the object has keys that were never read, naming them.
  void finish() const;

 private:
  template <typename T>
  T convert(const Json& value, const std::string& key) const {
    try {
      return value.get<T>();
    } catch (const nlohmann::json::exception& e) {
      throw Error(ErrorCode::kInvalidInput, where_ + "." + key + ": " + type_mismatch(value, e.what()));
    }
  }
  static std::string type_mismatch(const Json& value, const char* what);

  const Json& object_;
  std::string where_;
  std::set<std::string> read_keys_;
};

}  // namespace mrnav::json
