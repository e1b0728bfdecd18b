// Escaping for the report formats.
#pragma once

#include <string>

namespace motionlab::report {

inline std::string html_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '<') o += "&lt;";
    else if (ch == '>') o += "&gt;";
    else if (ch == '&') o += "&amp;";
    else if (ch == '"') o += "&quot;";
    else o += ch;
  }
  return o;
}

inline std::string tex_escape(const std::string& s) {
  std::string o;
  for (char ch : s) {
    if (ch == '%' || ch == '&' || ch == '_' || ch == '#' || ch == '$') o += std::string("\\") + ch;
    else o += ch;
  }
  return o;
}

}  // namespace motionlab::report
