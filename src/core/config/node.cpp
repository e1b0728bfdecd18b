#include "core/config/node.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <map>

#include "core/config/yaml_guard.hpp"
#include "core/fs.hpp"
#include "core/strings.hpp"

namespace fs = std::filesystem;

namespace motionlab::config {

std::string Origin::where() const {
  std::string s = file.empty() ? "<config>" : file;
  if (!override.empty()) return s + ": override '" + override + "'";
  if (line > 0) s += ":" + std::to_string(line);
  return s;
}

const Node* Node::find(const std::string& key) const {
  for (const auto& [k, v] : entries)
    if (k == key) return &v;
  return nullptr;
}

Node* Node::find(const std::string& key) {
  for (auto& [k, v] : entries)
    if (k == key) return &v;
  return nullptr;
}

Node& Node::set(const std::string& key, Node value) {
  if (Node* n = find(key)) {
    *n = std::move(value);
    return *n;
  }
  entries.emplace_back(key, std::move(value));
  return entries.back().second;
}

bool Node::erase(const std::string& key) {
  auto it = std::find_if(entries.begin(), entries.end(), [&](const auto& e) { return e.first == key; });
  if (it == entries.end()) return false;
  entries.erase(it);
  return true;
}

const char* Node::kind_name() const {
  switch (kind) {
    case Kind::kNull: return "null";
    case Kind::kScalar: return "a scalar";
    case Kind::kSequence: return "a list";
    case Kind::kMapping: return "a mapping";
  }
  return "?";
}

namespace {

std::string dotted(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

Node convert(const YAML::Node& y, const Origin& base_origin, const std::string& path, bool from_file) {
  Node n;
  n.origin = base_origin;
  if (from_file) n.origin.line = y.Mark().line >= 0 ? y.Mark().line + 1 : -1;
  const std::string& tag = y.Tag();
  switch (y.Type()) {
    case YAML::NodeType::Undefined:
    case YAML::NodeType::Null:
      n.kind = Node::Kind::kNull;
      break;
    case YAML::NodeType::Scalar:
      n.kind = Node::Kind::kScalar;
      n.scalar = y.Scalar();
      n.quoted = tag == "!";
      // yaml-cpp writes some escapes ("\_", "\N", "\xA0" in double quotes) as single Latin-1 bytes: a
      // value that is no UTF-8 after the escapes is refused here, not where it is turned into JSON (found by
      // fuzz_config_yaml).
      if (find_invalid_utf8(n.scalar))
        throw ConfigError(n.origin.where() + ": " + (path.empty() ? "<top level>" : path) +
                          ": the value is no valid UTF-8 after its YAML escapes");
      break;
    case YAML::NodeType::Sequence:
      n.kind = Node::Kind::kSequence;
      for (std::size_t i = 0; i < y.size(); ++i)
        n.items.push_back(convert(y[i], base_origin, path + "[" + std::to_string(i) + "]", from_file));
      break;
    case YAML::NodeType::Map: {
      n.kind = Node::Kind::kMapping;
      std::map<std::string, int> first_line;
      for (auto it = y.begin(); it != y.end(); ++it) {
        // Copies: yaml-cpp's iterator -> returns a temporary proxy, references into it dangle.
        const YAML::Node k = it->first;
        const YAML::Node val = it->second;
        const int kline = from_file ? k.Mark().line + 1 : -1;
        if (!k.IsScalar()) {
          Origin o = base_origin;
          o.line = kline;
          throw ConfigError(o.where() + ": " + (path.empty() ? "<top level>" : path) +
                            ": mapping keys must be plain strings");
        }
        const std::string key = k.Scalar();
        const std::string full = dotted(path, key);
        auto [pos, inserted] = first_line.emplace(key, kline);
        if (!inserted) {
          Origin o = base_origin;
          o.line = kline;
          throw ConfigError(o.where() + ": " + full + ": duplicate key (first defined at line " +
                            std::to_string(pos->second) + ")");
        }
        Node child = convert(val, base_origin, full, from_file);
        if (from_file) child.origin.line = kline;  // errors about a value point at its key's line
        n.entries.emplace_back(key, std::move(child));
      }
      break;
    }
  }
  if (tag == "!replace") {
    if (n.kind != Node::Kind::kMapping) {
      throw ConfigError(n.origin.where() + ": " + path + ": !replace applies to mappings only");
    }
    n.replace = true;
  } else if (!tag.empty() && tag != "!" && tag != "?" && tag.rfind("tag:yaml.org,2002:", 0) != 0) {
    throw ConfigError(n.origin.where() + ": " + (path.empty() ? "<top level>" : path) + ": unknown tag '" + tag +
                      "' (only !replace is supported)");
  }
  return n;
}

Node parse_any(const std::string& text, const Origin& origin, bool from_file) {
  if (auto bad = find_invalid_utf8(text)) {
    const int line = 1 + int(std::count(text.begin(), text.begin() + std::ptrdiff_t(*bad), '\n'));
    Origin o = origin;
    if (from_file) o.line = line;
    throw ConfigError(o.where() + ": invalid UTF-8 at byte " + std::to_string(*bad));
  }
  // One document, no NUL, bounded size, depth and alias expansion, no duplicate key (yaml_guard.hpp).
  const YAML::Node y = load_yaml_guarded(text, origin.where(), from_file);
  return convert(y, origin, "", from_file);
}

// The key part of an override must be a dotted path of identifiers.
bool valid_segment(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  return true;
}

Node load_rec(const fs::path& path, std::vector<fs::path>& stack, const Origin* requested_by,
              const std::string& requested_as) {
  std::error_code ec;
  const fs::path canon = fs::weakly_canonical(path, ec);
  const fs::path key = ec ? path : canon;
  if (requested_by) {
    if (!fs::exists(path))
      throw ConfigError(requested_by->where() + ": base: no such file '" + requested_as + "' (resolved to " +
                        key.string() + ")");
    if (std::find(stack.begin(), stack.end(), key) != stack.end()) {
      std::string chain;
      for (const auto& p : stack) chain += p.filename().string() + " -> ";
      chain += key.filename().string();
      throw ConfigError(requested_by->where() + ": base: inheritance cycle " + chain);
    }
  }
  if (stack.size() >= kMaxBaseDepth)  // a 2,000-deep chain once overflowed the stack (signal 11)
    throw ConfigError((requested_by ? requested_by->where() : path.string()) + ": base: the chain of bases is deeper than " +
                      std::to_string(kMaxBaseDepth) + " files");
  std::string text;
  try {
    text = read_file(path, kMaxYamlBytes);
  } catch (const InputError& e) {
    throw ConfigError(e.what());
  }
  Origin origin;
  origin.file = path.string();
  if (trim(text).empty() || text.find_first_not_of(" \t\r\n") == std::string::npos)
    throw ConfigError(origin.where() + ": empty config file (expected a mapping of keys)");
  Node root = parse_any(text, origin, true);
  if (root.kind != Node::Kind::kMapping)
    throw ConfigError(origin.where() + ": expected a mapping of keys at the top level, got " +
                      std::string(root.kind_name()));

  stack.push_back(key);
  Node merged;
  merged.kind = Node::Kind::kMapping;
  merged.origin = root.origin;
  if (const Node* base = root.find("base")) {
    std::vector<const Node*> refs;
    if (base->kind == Node::Kind::kScalar) {
      refs.push_back(base);
    } else if (base->kind == Node::Kind::kSequence) {
      for (const auto& item : base->items) refs.push_back(&item);
    }
    if (refs.empty())
      throw ConfigError(base->origin.where() + ": base: expected a file path or a list of file paths, got " +
                        std::string(base->kind_name()));
    for (const Node* r : refs) {
      if (r->kind != Node::Kind::kScalar || r->scalar.empty())
        throw ConfigError(r->origin.where() + ": base: expected a file path, got " + std::string(r->kind_name()));
      const fs::path target = fs::path(r->scalar).is_absolute() ? fs::path(r->scalar)
                                                                 : path.parent_path() / r->scalar;
      Node b = load_rec(target, stack, &r->origin, r->scalar);
      merge_into(merged, b);
    }
    root.erase("base");
  }
  stack.pop_back();
  merge_into(merged, root);
  return merged;
}

}  // namespace

Node parse_yaml(const std::string& text, const std::string& file) {
  Origin o;
  o.file = file;
  return parse_any(text, o, true);
}

Node load_config_tree(const fs::path& path) {
  std::vector<fs::path> stack;
  try {
    return load_rec(path, stack, nullptr, "");
  } catch (const fs::filesystem_error& e) {  // a base path the system refuses (found by fuzz_sweep_spec: too long)
    throw ConfigError(path.string() + ": " + e.code().message() + ": " + e.path1().string().substr(0, 200));
  }
}

void merge_into(Node& target, const Node& overlay) {
  if (target.kind == Node::Kind::kMapping && overlay.kind == Node::Kind::kMapping && !overlay.replace) {
    for (const auto& [k, v] : overlay.entries) {
      if (Node* existing = target.find(k)) {
        merge_into(*existing, v);
      } else {
        // The !replace flag travels with the mapping, so that it also replaces what an including file's
        // earlier bases set.
        target.entries.emplace_back(k, v);
      }
    }
    return;
  }
  target = overlay;
}

void apply_override(Node& root, const std::string& text, const std::string& config_file) {
  Origin origin;
  origin.file = config_file;
  origin.override = text;
  const auto eq = text.find('=');
  if (eq == std::string::npos)
    throw ConfigError(origin.where() + ": bad override syntax, expected key=value");
  const std::string key = text.substr(0, eq);
  const std::vector<std::string> parts = split(key, '.');
  for (const auto& p : parts)
    if (!valid_segment(p))
      throw ConfigError(origin.where() + ": bad override syntax, '" + key +
                        "' is not a dotted key (letters, digits, '_' and '-' between dots)");
  if (parts.front() == "base")
    throw ConfigError(origin.where() + ": base: cannot be overridden from the command line");

  Node value = parse_any(text.substr(eq + 1), origin, false);
  Node* cur = &root;
  std::string done;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    done = done.empty() ? parts[i] : done + "." + parts[i];
    Node* next = cur->find(parts[i]);
    if (!next) {
      Node m;
      m.kind = Node::Kind::kMapping;
      m.origin = origin;
      next = &cur->set(parts[i], std::move(m));
    } else if (next->kind != Node::Kind::kMapping) {
      throw ConfigError(origin.where() + ": " + key + ": '" + done + "' is " + next->kind_name() +
                        ", not a section that has keys");
    }
    cur = next;
  }
  cur->set(parts.back(), std::move(value));
}

}  // namespace motionlab::config
