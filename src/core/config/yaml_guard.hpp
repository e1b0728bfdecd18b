// The guard every YAML text passes before motionlab reads it (configs, overrides, sweep specs): one
// document, no NUL byte, bounded size, depth and node count after alias expansion (an alias bomb is
// refused, not expanded), duplicate keys refused. docs/reliability.md, "Limits", lists the numbers.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstddef>
#include <string>

namespace motionlab::config {

constexpr std::size_t kMaxYamlBytes = std::size_t(4) << 20;  // 4 MiB per file
constexpr std::size_t kMaxYamlNodes = 200000;                // nodes after alias expansion
constexpr int kMaxYamlDepth = 64;                            // nesting of mappings and lists

// Parses `text` (already checked to be UTF-8) into one YAML document. `where` names the source in errors
// ("file.yaml" or "file.yaml: override 'k=v'"); `with_lines` adds ":LINE" after it. InputError (as
// ConfigError, exit 2) for every problem.
YAML::Node load_yaml_guarded(const std::string& text, const std::string& where, bool with_lines);

}  // namespace motionlab::config
