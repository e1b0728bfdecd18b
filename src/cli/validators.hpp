// Checks of numeric flags. CLI::Range lets NaN through (every comparison with it is false) and CLI11 reads
// integers in hex, octal and binary too: number_in takes decimal notation only (the config reader's syntax,
// core/config/schema.hpp), finite, within [lo, hi].
#pragma once

#include <CLI/CLI.hpp>

#include <cstdio>
#include <string>

#include "core/config/schema.hpp"

namespace motionlab::cli {

inline CLI::Validator number_in(double lo, double hi, bool integral = false) {
  auto text_of = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, v == double(static_cast<long long>(v)) ? "%.0f" : "%g", v);
    return std::string(buf);
  };
  const std::string range = "[" + text_of(lo) + ", " + text_of(hi) + "]";
  return CLI::Validator(
      [lo, hi, integral, range](std::string& text) -> std::string {
        double v = 0;
        if (!config::decimal_syntax(text, integral) || !config::parse_number(text, v))
          return "expected " + std::string(integral ? "an integer" : "a number") + " in " + range + ", got '" + text + "'";
        if (!(v >= lo && v <= hi)) return "'" + text + "' is out of range " + range;
        return "";
      },
      (integral ? "INT in " : "NUMBER in ") + range);
}
inline CLI::Validator integer_in(double lo, double hi) { return number_in(lo, hi, true); }

}  // namespace motionlab::cli
