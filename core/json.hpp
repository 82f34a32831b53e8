#pragma once
// Strict JSON configs: every key is read into a plain struct field, and a key
// that nobody read is an error naming it (STYLE.md: unknown keys are an
// error, units in key names). This header is the project's adapter to
// nlohmann_json.

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <string_view>
#include <limits>
#include <type_traits>
#include <vector>

#include "core/error.hpp"

namespace mrnav::json {

using Json = nlohmann::json;

// What a JSON input may be, checked before it is parsed: nothing after the
// parser walks a value recursively deeper than this (nlohmann's dump, copy
// and compare recurse), and no config of mrnav is near these sizes.
inline constexpr int kMaxNesting = 64;
inline constexpr std::size_t kMaxTextBytes = std::size_t{64} << 20;
inline constexpr std::size_t kMaxStringBytes = std::size_t{1} << 20;

// Parses a file; errors name the file, line and column (and, for nesting,
// the path of keys: "scene.json: objects[0].center_mm: nesting deeper than 64").
Json parse_file(const std::filesystem::path& path);
Json parse_text(std::string_view text, std::string_view where);

// "a number", "an array of 3 numbers", ...: what a value of type T must be,
// for error messages (plural: "numbers", for the elements of an array).
template <typename T>
std::string expected_kind(bool plural = false) {
  const auto name = [plural](const char* one, const char* many) { return std::string(plural ? many : one); };
  if constexpr (std::is_same_v<T, Json>) {
    return name("a JSON value", "JSON values");
  } else if constexpr (std::is_same_v<T, bool>) {
    return name("a boolean (true or false)", "booleans");
  } else if constexpr (std::is_integral_v<T> && std::is_unsigned_v<T>) {
    return name("a whole number >= 0", "whole numbers >= 0");
  } else if constexpr (std::is_integral_v<T>) {
    return name("a whole number", "whole numbers");
  } else if constexpr (std::is_floating_point_v<T>) {
    return name("a number", "numbers");
  } else if constexpr (std::is_same_v<T, std::string>) {
    return name("a string", "strings");
  } else if constexpr (requires { typename T::value_type; std::tuple_size<T>::value; }) {
    return name("an array of ", "arrays of ") + std::to_string(std::tuple_size<T>::value) + " " +
           expected_kind<typename T::value_type>(true);
  } else if constexpr (requires { typename T::value_type; typename T::allocator_type; }) {
    return name("an array of ", "arrays of ") + expected_kind<typename T::value_type>(true);
  } else {
    return name("a value of another type", "values of another type");
  }
}

// Whether a number in `value` (or in each element of an array of them) is one
// T can hold: nlohmann's get<T>() casts without a check, so 3.3e58 read as an
// unsigned is undefined behaviour, -64 wraps to 2^64 - 64 and 2.5 truncates.
// Values of the wrong type pass: get<T>() then refuses them itself.
template <typename T>
bool number_fits(const Json& value) {
  if constexpr (std::is_same_v<T, bool>) {
    return true;
  } else if constexpr (std::is_integral_v<T>) {
    using Limits = std::numeric_limits<T>;
    if (value.is_number_unsigned()) return value.get<std::uint64_t>() <= static_cast<std::uint64_t>(Limits::max());
    if (value.is_number_integer()) {
      const std::int64_t v = value.get<std::int64_t>();
      if (v < 0) return std::is_signed_v<T> && v >= static_cast<std::int64_t>(Limits::min());
      return static_cast<std::uint64_t>(v) <= static_cast<std::uint64_t>(Limits::max());
    }
    if (value.is_number_float()) {
      const double v = value.get<double>();
      const double bound = std::ldexp(1.0, Limits::digits);  // max + 1, exact in a double
      return std::isfinite(v) && v == std::floor(v) && v < bound && v >= (std::is_signed_v<T> ? -bound : 0.0);
    }
    return true;
  } else if constexpr (std::is_floating_point_v<T>) {
    if (!value.is_number_float()) return true;
    const double v = value.get<double>();
    return !std::isfinite(v) || std::fabs(v) <= static_cast<double>(std::numeric_limits<T>::max());
  } else if constexpr (requires { typename T::value_type; } && !std::is_same_v<T, std::string> && !std::is_same_v<T, Json>) {
    if (!value.is_array()) return true;
    for (const Json& element : value)
      if (!number_fits<typename T::value_type>(element)) return false;
    return true;
  } else {
    return true;
  }
}

// The value as an error message shows it: its type and, cut short, its text.
std::string describe_found(const Json& value);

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
  // The array at `key` (marked read), refused when it has more than
  // `max_entries` entries: sizes are bounded before any work starts.
  const Json& array(std::string_view key, std::size_t max_entries);
  std::string child_where(std::string_view key) const { return where_ + "." + std::string(key); }

  // Throws if the object has keys that were never read, naming them.
  void finish() const;

 private:
  template <typename T>
  T convert(const Json& value, const std::string& key) const {
    if (number_fits<T>(value)) {
      try {
        return value.get<T>();
      } catch (const nlohmann::json::exception&) {  // its text names nlohmann's types, not the user's field
      }
    }
    throw Error(ErrorCode::kInvalidInput, where_ + "." + key + ": expected " + expected_kind<T>() + ", got " + describe_found(value));
  }

  const Json& object_;
  std::string where_;
  std::set<std::string> read_keys_;
};

}  // namespace mrnav::json
