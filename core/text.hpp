#pragma once
// Text of lists, for messages and reports (one join for the project).

#include <string>
#include <string_view>

namespace mrnav {

struct AsText {
  template <typename T>
  std::string operator()(const T& item) const {
    return std::string(item);
  }
};

// The items, each written by `text` (default: the item itself as a string), with `separator` between.
template <typename Range, typename Text = AsText>
std::string join(const Range& items, std::string_view separator, Text text = {}) {
  std::string out;
  bool first = true;
  for (const auto& item : items) {
    if (!first) out += separator;
    out += text(item);
    first = false;
  }
  return out;
}

}  // namespace mrnav
