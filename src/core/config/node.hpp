// The config tree: YAML parsed into nodes that remember where each value came from (file, line, or a
// command-line override), with `base:` inheritance, deep merge and dotted overrides.
#pragma once

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/error.hpp"

namespace motionlab::config {

// Bad config: exit code 2, message "<file>:<line>: <dotted.key>: <what is wrong>".
class ConfigError : public InputError {
 public:
  using InputError::InputError;
};

struct Origin {
  std::string file;      // the file the value was read from (for overrides: the config given on the command line)
  int line = -1;         // 1-based, -1 when unknown
  std::string override;  // the `key=value` text when the value came from the command line
  std::string where() const;
};

struct Node {
  enum class Kind { kNull, kScalar, kSequence, kMapping };
  Kind kind = Kind::kNull;
  std::string scalar;
  bool quoted = false;   // a quoted scalar is always a string
  bool replace = false;  // tagged !replace: replaces the base mapping instead of merging into it
  std::vector<Node> items;
  std::vector<std::pair<std::string, Node>> entries;  // mapping entries in file order
  Origin origin;

  const Node* find(const std::string& key) const;
  Node* find(const std::string& key);
  Node& set(const std::string& key, Node value);  // replaces or appends
  bool erase(const std::string& key);
  const char* kind_name() const;
};

// Parses YAML text into a Node (no base resolution). Duplicate keys, invalid UTF-8 and syntax errors are
// ConfigErrors naming `file`.
Node parse_yaml(const std::string& text, const std::string& file);

// The deepest `base:` chain a config may have (files from the one given to the last base).
constexpr std::size_t kMaxBaseDepth = 32;

// Reads a config file and resolves its `base:` chain (paths relative to each file, several bases merged in
// order, cycles detected). The result has no `base` key.
Node load_config_tree(const std::filesystem::path& path);

// Deep merge: mappings merge key by key unless `overlay` is tagged !replace; anything else replaces.
void merge_into(Node& target, const Node& overlay);

// Applies one `dotted.key=value` override; the value is parsed as YAML (so `x=[1, 2]` is a list).
void apply_override(Node& root, const std::string& text, const std::string& config_file);

}  // namespace motionlab::config
