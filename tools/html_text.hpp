#pragma once
// Text placed into the HTML reports the commands write.

#include <string>

namespace mrnav::tools {

inline std::string html_escape(const std::string& s) {
  std::string out;
  for (char ch : s) out += ch == '<' ? "&lt;" : ch == '>' ? "&gt;" : ch == '&' ? "&amp;" : std::string(1, ch);
  return out;
}

}  // namespace mrnav::tools
