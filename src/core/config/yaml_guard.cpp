#include "core/config/yaml_guard.hpp"

#include <yaml-cpp/eventhandler.h>

#include <algorithm>
#include <map>
#include <sstream>
#include <vector>

#include "core/config/node.hpp"
#include "core/strings.hpp"

namespace motionlab::config {

namespace {

struct Walk {
  const std::string& where;
  bool with_lines;
  std::size_t nodes = 0;

  std::string at(const YAML::Node& n) const {
    if (with_lines && n.Mark().line >= 0) return where + ":" + std::to_string(n.Mark().line + 1);
    return where;
  }
  void visit(const YAML::Node& n, const std::string& path, int depth) {
    if (++nodes > kMaxYamlNodes)
      throw ConfigError(at(n) + ": more than " + std::to_string(kMaxYamlNodes) +
                        " YAML nodes after alias expansion (an alias bomb?); refused");
    if (depth > kMaxYamlDepth)
      throw ConfigError(at(n) + ": " + (path.empty() ? "<top level>" : path) + ": nested deeper than " +
                        std::to_string(kMaxYamlDepth) + " levels");
    if (n.IsScalar()) {
      if (n.Scalar().find('\0') != std::string::npos)
        throw ConfigError(at(n) + ": " + (path.empty() ? "<top level>" : path) + ": a NUL character (an escape \\0 or \\x00) in a value");
    } else if (n.IsSequence()) {
      for (std::size_t i = 0; i < n.size(); ++i) visit(n[i], path + "[" + std::to_string(i) + "]", depth + 1);
    } else if (n.IsMap()) {
      std::map<std::string, int> seen;  // key -> its first line
      for (auto it = n.begin(); it != n.end(); ++it) {
        const YAML::Node k = it->first;
        const YAML::Node v = it->second;
        if (k.IsScalar()) {
          const std::string key = k.Scalar();
          const std::string full = path.empty() ? key : path + "." + key;
          if (key.find('\0') != std::string::npos)
            throw ConfigError(at(k) + ": " + (path.empty() ? "<top level>" : path) + ": a NUL character in a key");
          const auto [first, fresh] = seen.emplace(key, k.Mark().line + 1);
          if (!fresh)
            throw ConfigError(at(k) + ": " + one_line(full) + ": duplicate key" +
                              (with_lines ? " (first defined at line " + std::to_string(first->second) + ")" : std::string()));
          ++nodes;
          visit(v, full, depth + 1);
        } else {
          visit(k, path, depth + 1);
          visit(v, path, depth + 1);
        }
      }
    }
  }
};

// Counts the documents of a YAML stream (where each starts), ignoring their content.
struct DocumentCounter : YAML::EventHandler {
  std::vector<YAML::Mark> starts;
  void OnDocumentStart(const YAML::Mark& mark) override { starts.push_back(mark); }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override {}
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override {}
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {}
  void OnMapEnd() override {}
};

}  // namespace

YAML::Node load_yaml_guarded(const std::string& text, const std::string& where, bool with_lines) {
  auto line_of = [&](std::size_t byte) { return 1 + int(std::count(text.begin(), text.begin() + std::ptrdiff_t(byte), '\n')); };
  const std::string prefix = where;
  if (text.size() > kMaxYamlBytes)
    throw ConfigError(prefix + ": " + std::to_string(text.size()) + " bytes of YAML, more than the " +
                      std::to_string(kMaxYamlBytes >> 20) + " MiB accepted");
  if (const auto nul = text.find('\0'); nul != std::string::npos)
    throw ConfigError(prefix + (with_lines ? ":" + std::to_string(line_of(nul)) : std::string()) + ": a NUL byte at byte " +
                      std::to_string(nul) + " (not a text file?)");
  YAML::Node doc;
  try {
    doc = YAML::Load(text);
    // A second document: the parser's events, at most two documents' worth (YAML::LoadAll loops forever on
    // some malformed texts, found by fuzz_config_yaml: e.g. one that starts with ',').
    std::istringstream in(text);
    YAML::Parser parser(in);
    DocumentCounter counter;
    for (int n = 0; n < 2 && parser.HandleNextDocument(counter);) ++n;
    if (counter.starts.size() > 1) {
      const int line = counter.starts[1].line;
      const std::string at = with_lines && line >= 0 ? ":" + std::to_string(line + 1) : "";
      throw ConfigError(prefix + at + ": a second YAML document ('---'): one document per file");
    }
  } catch (const YAML::Exception& e) {
    const std::string at = with_lines && e.mark.line >= 0 ? ":" + std::to_string(e.mark.line + 1) : "";
    throw ConfigError(prefix + at + ": YAML syntax error: " + one_line(e.msg));
  }
  Walk w{prefix, with_lines};
  w.visit(doc, "", 0);
  return doc;
}

}  // namespace motionlab::config
