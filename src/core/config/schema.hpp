// Typed binding of config trees to C++ structs. A config struct lists its fields once, in
//   template <class V> void visit(V& v) { v("epochs", epochs, Rule().at_least(1).doc("...")); ... }
// and the same list drives reading (strict keys, types, ranges, suggestions), the canonical JSON form
// that hashes to the run id, and the key listing.
#pragma once

#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "core/config/node.hpp"
#include "core/strings.hpp"

namespace motionlab::config {

// Constraints and documentation of one field.
struct Rule {
  std::optional<double> lo, hi;
  bool lo_open = false, hi_open = false;
  std::vector<std::string> choices;
  std::optional<std::size_t> size;
  bool increasing = false;  // sequences: strictly increasing
  bool runtime = false;     // runtime-only: not part of the canonical form or the run id
  // A key added after results exist: left out of the canonical form while it holds this value (the
  // behaviour from before the key existed), so that the run ids of earlier results stay valid.
  std::optional<nlohmann::json> omit_at;
  std::string help;

  Rule& at_least(double v) { lo = v; lo_open = false; return *this; }
  Rule& greater_than(double v) { lo = v; lo_open = true; return *this; }
  Rule& at_most(double v) { hi = v; hi_open = false; return *this; }
  Rule& less_than(double v) { hi = v; hi_open = true; return *this; }
  Rule& between(double a, double b) { return at_least(a).at_most(b); }
  Rule& one_of(std::vector<std::string> c) { choices = std::move(c); return *this; }
  Rule& length(std::size_t n) { size = n; return *this; }
  Rule& strictly_increasing() { increasing = true; return *this; }
  Rule& runtime_only() { runtime = true; return *this; }
  Rule& added_later(nlohmann::json old_behaviour) { omit_at = std::move(old_behaviour); return *this; }
  Rule& doc(std::string h) { help = std::move(h); return *this; }

  std::string range_text(const std::string& noun = "a number") const;  // "a number >= 1", "an integer in [1, 9]"
};

template <class T, class = void>
struct is_section : std::false_type {};
template <class T>
struct is_section<T, std::void_t<decltype(std::declval<T&>().template visit<int>(std::declval<int&>()))>>
    : std::true_type {};

template <class T>
struct is_vector : std::false_type {};
template <class T>
struct is_vector<std::vector<T>> : std::true_type {};

template <class T>
struct is_array : std::false_type {};
template <class T, std::size_t N>
struct is_array<std::array<T, N>> : std::true_type {};

[[noreturn]] void fail_at(const Node& n, const std::string& key, const std::string& what);
std::string describe_scalar(const Node& n);

template <class T>
std::string type_name() {
  if constexpr (std::is_same_v<T, bool>) return "true or false";
  else if constexpr (std::is_integral_v<T>) return "an integer";
  else if constexpr (std::is_floating_point_v<T>) return "a number";
  else if constexpr (std::is_same_v<T, std::string>) return "a string";
  else if constexpr (is_vector<T>::value) return "a list of " + type_name<typename T::value_type>();
  else if constexpr (is_array<T>::value)
    return "a list of " + std::to_string(std::tuple_size<T>::value) + " " + type_name<typename T::value_type>();
  else return "a mapping";
}

template <class T>
void check_range(const Node& n, const std::string& key, T v, const Rule& r) {
  const double d = static_cast<double>(v);
  const bool below = r.lo && (r.lo_open ? !(d > *r.lo) : !(d >= *r.lo));
  const bool above = r.hi && (r.hi_open ? !(d < *r.hi) : !(d <= *r.hi));
  if (below || above) fail_at(n, key, "expected " + r.range_text(std::is_integral_v<T> ? "an integer" : "a number") + ", got " + describe_scalar(n));
}

class Reader;

template <class T>
void read_value(const Node& n, const std::string& key, T& out, const Rule& r);

// Reads the fields of one mapping and then rejects any key the struct does not declare.
class Reader {
 public:
  Reader(const Node& node, std::string prefix) : node_(node), prefix_(std::move(prefix)) {}

  template <class T>
  Reader& operator()(const char* key, T& value, const Rule& rule = Rule()) {
    known_.emplace_back(key);
    if (const Node* child = node_.find(key)) read_value(*child, full(key), value, rule);
    return *this;
  }
  void finish() const;  // unknown keys -> ConfigError with the closest valid key

 private:
  std::string full(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  const Node& node_;
  std::string prefix_;
  std::vector<std::string> known_;
};

// Decimal notation only: [+-]digits[.digits][e[+-]digits] (or .5, 5.): what YAML 1.2 calls a number. strtod
// alone also took hex floats (0x1p-10), "infinity" spelled out and leading blanks.
inline bool decimal_syntax(const std::string& s, bool integral) {
  std::size_t i = 0;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  std::size_t digits = 0;
  while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  if (integral) return digits > 0 && i == s.size();
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++digits;
  }
  if (digits == 0) return false;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    ++i;
    if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
    std::size_t e = 0;
    while (i < s.size() && std::isdigit(static_cast<unsigned char>(s[i]))) ++i, ++e;
    if (e == 0) return false;
  }
  return i == s.size();
}

template <class T>
bool parse_number(const std::string& s, T& out) {
  if (s.empty() || !decimal_syntax(s, std::is_integral_v<T>)) return false;
  errno = 0;
  char* end = nullptr;
  if constexpr (std::is_integral_v<T>) {
    const long long v = std::strtoll(s.c_str(), &end, 10);
    if (errno || *end || v < std::numeric_limits<T>::min() || v > std::numeric_limits<T>::max()) return false;
    out = static_cast<T>(v);
  } else {
    const double v = std::strtod(s.c_str(), &end);
    if (errno || *end || !std::isfinite(v)) return false;
    out = static_cast<T>(v);
  }
  return true;
}

template <class T>
void read_value(const Node& n, const std::string& key, T& out, const Rule& r) {
  if constexpr (is_section<T>::value) {
    if (n.kind != Node::Kind::kMapping)
      fail_at(n, key, "expected a mapping of keys, got " + describe_scalar(n));
    Reader sub(n, key);
    out.visit(sub);
    sub.finish();
  } else if constexpr (is_vector<T>::value || is_array<T>::value) {
    using E = typename T::value_type;
    if (n.kind != Node::Kind::kSequence) fail_at(n, key, "expected " + type_name<T>() + ", got " + describe_scalar(n));
    std::size_t expected = r.size.value_or(0);
    if constexpr (is_array<T>::value) expected = std::tuple_size<T>::value;
    if (expected && n.items.size() != expected)
      fail_at(n, key, "expected a list of " + std::to_string(expected) + " values, got " +
                          std::to_string(n.items.size()));
    Rule element = r;
    element.size.reset();
    element.increasing = false;
    T tmp{};
    if constexpr (is_vector<T>::value) tmp.resize(n.items.size());
    for (std::size_t i = 0; i < n.items.size(); ++i)
      read_value(n.items[i], key + "[" + std::to_string(i) + "]", tmp[i], element);
    if constexpr (std::is_arithmetic_v<E>) {
      if (r.increasing)
        for (std::size_t i = 1; i < tmp.size(); ++i)
          if (!(tmp[i - 1] < tmp[i])) fail_at(n, key, "expected strictly increasing values");
    }
    out = std::move(tmp);
  } else if constexpr (std::is_same_v<T, bool>) {
    if (n.kind == Node::Kind::kScalar && !n.quoted && (n.scalar == "true" || n.scalar == "True")) {
      out = true;
    } else if (n.kind == Node::Kind::kScalar && !n.quoted && (n.scalar == "false" || n.scalar == "False")) {
      out = false;
    } else {
      fail_at(n, key, "expected true or false, got " + describe_scalar(n));
    }
  } else if constexpr (std::is_arithmetic_v<T>) {
    T v{};
    if (n.kind != Node::Kind::kScalar || n.quoted || !parse_number(n.scalar, v))
      fail_at(n, key, "expected " + (r.lo || r.hi ? r.range_text(type_name<T>()) : type_name<T>()) + ", got " + describe_scalar(n));
    check_range(n, key, v, r);
    out = v;
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (n.kind != Node::Kind::kScalar) fail_at(n, key, "expected a string, got " + describe_scalar(n));
    if (!r.choices.empty() && std::find(r.choices.begin(), r.choices.end(), n.scalar) == r.choices.end()) {
      std::string msg = "expected one of " + join(r.choices, ", ") + ", got '" + n.scalar + "'";
      if (auto m = closest_match(n.scalar, r.choices)) msg += " (did you mean '" + *m + "'?)";
      fail_at(n, key, msg);
    }
    out = n.scalar;
  } else {
    static_assert(sizeof(T) == 0, "unsupported config field type");
  }
}

// Writes the fields to JSON. Canonical mode drops runtime-only fields and added-later ones at their old value.
class JsonWriter {
 public:
  JsonWriter(nlohmann::json& out, bool canonical) : out_(out), canonical_(canonical) {}

  template <class T>
  JsonWriter& operator()(const char* key, const T& value, const Rule& rule = Rule()) {
    if (canonical_ && rule.runtime) return *this;
    nlohmann::json j = to_json(value);
    if (canonical_ && rule.omit_at && j == *rule.omit_at) return *this;
    out_[key] = std::move(j);
    return *this;
  }

 private:
  template <class T>
  nlohmann::json to_json(const T& v) {
    if constexpr (is_section<T>::value) {
      nlohmann::json j = nlohmann::json::object();
      JsonWriter w(j, canonical_);
      const_cast<T&>(v).visit(w);
      return j;
    } else if constexpr (is_vector<T>::value || is_array<T>::value) {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& e : v) j.push_back(to_json(e));
      return j;
    } else {
      return nlohmann::json(v);
    }
  }
  nlohmann::json& out_;
  bool canonical_;
};

// One entry per leaf field: dotted key, expected type, default, doc, runtime flag.
struct KeyInfo {
  std::string key, type, default_json, help;
  bool runtime = false;
};

class KeyLister {
 public:
  KeyLister(std::vector<KeyInfo>& out, std::string prefix, bool runtime_parent = false)
      : out_(out), prefix_(std::move(prefix)), runtime_parent_(runtime_parent) {}

  template <class T>
  KeyLister& operator()(const char* key, T& value, const Rule& rule = Rule()) {
    const std::string full = prefix_.empty() ? key : prefix_ + "." + key;
    if constexpr (is_section<T>::value) {
      KeyLister sub(out_, full, runtime_parent_ || rule.runtime);
      value.visit(sub);
    } else {
      nlohmann::json j;
      JsonWriter w(j, false);
      w(key, value);
      std::string type = type_name<T>();
      if (!rule.choices.empty()) type = "one of " + join(rule.choices, ", ");
      else if (rule.lo || rule.hi) type = rule.range_text(type_name<T>());
      out_.push_back({full, type, j[key].dump(), rule.help, runtime_parent_ || rule.runtime});
    }
    return *this;
  }

 private:
  std::vector<KeyInfo>& out_;
  std::string prefix_;
  bool runtime_parent_;
};

// Checks values already in a struct against its rules: for options set outside a config file (command-line
// flags), so that a flag and a config key take the same values. ConfigError "<prefix>.<key>: expected ..., got
// ..." (NaN and Inf are never in range).
class RuleChecker {
 public:
  explicit RuleChecker(std::string prefix) : prefix_(std::move(prefix)) {}
  template <class T>
  RuleChecker& operator()(const char* key, T& value, const Rule& r = Rule()) {
    const std::string full = prefix_.empty() ? key : prefix_ + "." + key;
    if constexpr (is_section<T>::value) {
      RuleChecker sub(full);
      value.visit(sub);
    } else if constexpr (is_vector<T>::value || is_array<T>::value) {
      for (auto& e : value) {
        RuleChecker sub(prefix_);
        Rule element = r;
        element.size.reset();
        element.increasing = false;
        sub(key, e, element);
      }
      if constexpr (std::is_arithmetic_v<typename T::value_type>) {
        if (r.increasing)
          for (std::size_t i = 1; i < value.size(); ++i)
            if (!(value[i - 1] < value[i])) throw ConfigError(full + ": expected strictly increasing values");
      }
    } else if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
      const double d = static_cast<double>(value);
      const bool below = r.lo && (r.lo_open ? !(d > *r.lo) : !(d >= *r.lo));
      const bool above = r.hi && (r.hi_open ? !(d < *r.hi) : !(d <= *r.hi));
      if (!std::isfinite(d) || below || above) {
        char got[64];
        std::snprintf(got, sizeof got, "%.17g", d);
        throw ConfigError(full + ": expected " + (r.lo || r.hi ? r.range_text(type_name<T>()) : "a finite " + std::string("number")) +
                          ", got " + got);
      }
    } else if constexpr (std::is_same_v<T, std::string>) {
      if (!r.choices.empty() && std::find(r.choices.begin(), r.choices.end(), value) == r.choices.end())
        throw ConfigError(full + ": expected one of " + join(r.choices, ", ") + ", got '" + value + "'");
    }
    return *this;
  }

 private:
  std::string prefix_;
};

template <class T>
void check_rules(T& value, const std::string& prefix) {
  RuleChecker c(prefix);
  value.visit(c);
}

// Reads a whole config struct from a tree (the top-level mapping).
template <class T>
T bind(const Node& root) {
  T value{};
  read_value(root, "", value, Rule());
  return value;
}

// Reads a tree onto an existing struct: keys the tree lacks keep their current values (e.g. a preset's).
template <class T>
void bind_into(const Node& root, T& value) {
  read_value(root, "", value, Rule());
}

template <class T>
nlohmann::json to_json(const T& value, bool canonical) {
  nlohmann::json j = nlohmann::json::object();
  JsonWriter w(j, canonical);
  const_cast<T&>(value).visit(w);
  return j;
}

template <class T>
std::vector<KeyInfo> list_keys() {
  T value{};
  std::vector<KeyInfo> out;
  KeyLister l(out, "");
  value.visit(l);
  return out;
}

}  // namespace motionlab::config
