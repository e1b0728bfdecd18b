#include "core/config/schema.hpp"

#include <cmath>
#include <sstream>

namespace motionlab::config {

namespace {
// Integral bounds in full (2147483647, not 2.14748e+09); others as the shortest round text.
std::string num(double v) {
  if (v == std::floor(v) && std::abs(v) < 1e15) return std::to_string(static_cast<long long>(v));
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

std::string Rule::range_text(const std::string& noun) const {
  if (lo && hi) return noun + " in " + (lo_open ? "(" : "[") + num(*lo) + ", " + num(*hi) + (hi_open ? ")" : "]");
  if (lo) return noun + (lo_open ? " > " : " >= ") + num(*lo);
  if (hi) return noun + (hi_open ? " < " : " <= ") + num(*hi);
  return noun;
}

void fail_at(const Node& n, const std::string& key, const std::string& what) {
  throw ConfigError(n.origin.where() + ": " + (key.empty() ? "<top level>" : key) + ": " + what);
}

std::string describe_scalar(const Node& n) {
  switch (n.kind) {
    case Node::Kind::kNull: return "null";
    case Node::Kind::kScalar: return (n.quoted ? "the string '" : "'") + n.scalar + "'";
    case Node::Kind::kSequence: return "a list";
    case Node::Kind::kMapping: return "a mapping";
  }
  return "?";
}

void Reader::finish() const {
  for (const auto& [k, v] : node_.entries) {
    if (std::find(known_.begin(), known_.end(), k) != known_.end()) continue;
    const std::string key = full(k);
    std::string msg = "unknown key";
    if (auto m = closest_match(k, known_)) msg += " (did you mean '" + full(*m) + "'?)";
    else msg += " (valid keys here: " + join(known_, ", ") + ")";
    // Point at the key's own line (a mapping value's origin is its first child).
    throw ConfigError(v.origin.where() + ": " + key + ": " + msg);
  }
}

}  // namespace motionlab::config
