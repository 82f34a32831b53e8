#include "core/json.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/unknown_keys.hpp"

namespace mrnav::json {
namespace {

struct TextPosition {
  std::size_t line = 1;
  std::size_t column = 1;
};

TextPosition position_of(std::string_view text, std::size_t byte) {
  TextPosition p;
  for (std::size_t i = 0; i < byte && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++p.line;
      p.column = 1;
    } else {
      ++p.column;
    }
  }
  return p;
}

std::string at_position(std::string_view text, std::size_t byte) {
  const TextPosition p = position_of(text, byte);
  return "line " + std::to_string(p.line) + ", column " + std::to_string(p.column);
}

// One open array or object of the scan below: the key or index being read in it.
struct OpenValue {
  bool object = false;
  std::string key;
  std::size_t index = 0;
};

// "objects[0].center_mm": the open values down to the deepest named key, so
// that a refusal names the field rather than 64 levels of "[0]".
std::string key_path(const std::vector<OpenValue>& open) {
  std::size_t last_key = 0;
  for (std::size_t i = 0; i < open.size(); ++i) {
    if (open[i].object) last_key = i + 1;
  }
  std::string path;
  for (std::size_t i = 0; i < last_key; ++i) {
    if (open[i].object) {
      path += (path.empty() ? "" : ".") + quote_found(open[i].key, 40);
    } else {
      path += "[" + std::to_string(open[i].index) + "]";
    }
  }
  return path.empty() ? "the top level" : path;
}

// A lexical pass before nlohmann parses: nesting and string lengths bounded,
// iteratively (a file nested 10^5 deep must be refused, not overflow the stack
// of a recursive walk). Syntax errors are left to the parser.
void check_limits(std::string_view text, std::string_view where) {
  std::vector<OpenValue> open;
  std::string last_string;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '"') {
      const std::size_t start = ++i;
      while (i < text.size() && text[i] != '"') i += text[i] == '\\' ? 2 : 1;
      if (i - start > kMaxStringBytes) {
        throw Error(ErrorCode::kInvalidInput, std::string(where) + ": " + key_path(open) + ": a string longer than " +
                                                  std::to_string(kMaxStringBytes) + " bytes at " + at_position(text, start));
      }
      last_string.assign(text.substr(start, std::min(i, text.size()) - start));
    } else if (c == '[' || c == '{') {
      if (open.size() >= static_cast<std::size_t>(kMaxNesting)) {
        throw Error(ErrorCode::kInvalidInput, std::string(where) + ": " + key_path(open) + ": nesting deeper than " +
                                                  std::to_string(kMaxNesting) + " at " + at_position(text, i));
      }
      open.push_back({c == '{', {}, 0});
    } else if ((c == ']' || c == '}') && !open.empty()) {
      open.pop_back();
    } else if (c == ':' && !open.empty() && open.back().object) {
      open.back().key = last_string;
    } else if (c == ',' && !open.empty() && !open.back().object) {
      ++open.back().index;
    }
  }
}

// nlohmann's message without its "[json.exception.parse_error.101] parse error
// at line 1, column 7: " prefix, cut short (its "last read" can quote a whole token).
std::string parse_problem(const char* what) {
  std::string_view text(what);
  const std::size_t colon = text.find(": ");
  if (text.starts_with("[json.exception.") && colon != std::string_view::npos) text.remove_prefix(colon + 2);
  return quote_found(text, 160);
}

// Refused before it is read whole (parse_file) or parsed (parse_text).
void check_size(std::size_t bytes, std::string_view where) {
  if (bytes > kMaxTextBytes) {
    throw Error(ErrorCode::kInvalidInput, std::string(where) + ": " + std::to_string(bytes) + " bytes, more than the " +
                                              std::to_string(kMaxTextBytes) + " a JSON input may have");
  }
}

}  // namespace

Json parse_text(std::string_view text, std::string_view where) {
  check_size(text.size(), where);
  check_limits(text, where);
  try {
    return Json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(ErrorCode::kInvalidInput,
                std::string(where) + ": not valid JSON at " + at_position(text, e.byte == 0 ? 0 : e.byte - 1) + ": " + parse_problem(e.what()));
  } catch (const nlohmann::json::exception& e) {  // out_of_range: a number that overflows a double
    throw Error(ErrorCode::kInvalidInput, std::string(where) + ": not valid JSON: " + parse_problem(e.what()));
  }
}

Json parse_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(ErrorCode::kNotFound, path.string() + ": cannot open");
  std::error_code ec;
  if (const auto bytes = std::filesystem::file_size(path, ec); !ec) check_size(bytes, path.string());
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

const Json& ObjectReader::array(std::string_view key, std::size_t max_entries) {
  const Json& a = child(key);
  const std::string at = child_where(key);
  if (!a.is_array()) throw Error(ErrorCode::kInvalidInput, at + ": expected an array, got " + describe_found(a));
  if (a.size() > max_entries) {
    throw Error(ErrorCode::kInvalidInput, at + ": " + std::to_string(a.size()) + " entries, more than the limit of " +
                                              std::to_string(max_entries));
  }
  return a;
}

std::string unknown_keys(const std::vector<std::string>& keys) {
  std::string named;
  for (std::size_t i = 0; i < keys.size() && i < 5; ++i) named += (i == 0 ? "\"" : ", \"") + quote_found(keys[i]) + "\"";
  if (keys.size() > 5) named += " and " + std::to_string(keys.size() - 5) + " more";
  return named;
}

void ObjectReader::finish() const {
  std::vector<std::string> unknown;
  for (const auto& [key, value] : object_.items())
    if (read_keys_.count(key) == 0) unknown.push_back(key);
  if (!unknown.empty()) throw Error(ErrorCode::kInvalidInput, where_ + ": unknown key(s) " + unknown_keys(unknown));
}

std::string describe_found(const Json& value) {
  // dump() is safe here: parse_text bounded the nesting.
  const std::string text = quote_found(value.dump(), 40);
  if (value.is_array()) return "an array of " + std::to_string(value.size()) + " (" + text + ")";
  if (value.is_object()) return "an object (" + text + ")";
  if (value.is_string()) return "the string " + text;
  return text;
}

}  // namespace mrnav::json
