// Command-line flags from a config struct's schema (its `visit`): one flag per key, --key with '_' as '-'
// and a trailing _deg dropped (max_angle_deg -> --max-angle), the key's doc as help; a bool key is a
// switch, a list of N numbers takes N values. Values are checked afterwards with config::check_rules, so a
// flag takes what the config key takes; check_flags names the flag in the error.
#pragma once

#include <CLI/CLI.hpp>

#include <cstring>
#include <string>
#include <type_traits>

#include "core/config/schema.hpp"
#include "core/error.hpp"

namespace motionlab::cli {

inline std::string flag_of_key(std::string key) {
  if (key.size() > 4 && key.compare(key.size() - 4, 4, "_deg") == 0) key.resize(key.size() - 4);
  for (char& c : key)
    if (c == '_') c = '-';
  return "--" + key;
}

class FlagBinder {
 public:
  explicit FlagBinder(CLI::App* app) : app_(app) {}
  template <class T>
  FlagBinder& operator()(const char* key, T& value, const config::Rule& rule = config::Rule()) {
    static_assert(!config::is_section<T>::value, "flags bind leaf keys only");
    if constexpr (std::is_same_v<T, bool>) app_->add_flag(flag_of_key(key), value, rule.help);
    else app_->add_option(flag_of_key(key), value, rule.help)->capture_default_str();
    return *this;
  }

 private:
  CLI::App* app_;
};

template <class T>
void add_schema_flags(CLI::App* app, T& options) {
  FlagBinder b(app);
  options.visit(b);
}

// check_rules on options read from flags; a failure names the flag: "--distance (data.ground.distance: ...)".
template <class T>
void check_flags(T& options, const std::string& prefix) {
  try {
    config::check_rules(options, prefix);
  } catch (const InputError& e) {
    std::string key = std::string(e.what()).substr(prefix.size() + 1);
    key = key.substr(0, key.find_first_of(":["));
    throw InputError(flag_of_key(key) + " (" + e.what() + ")");
  }
}

}  // namespace motionlab::cli
