// Factorial analysis of a `grid` sweep: each axis's main effect (the mean change of an error column when the
// axis goes from its first level to another, averaged over every combination of the other axes and over the
// seeds, paired by seed number) and the two-way interactions (how much one axis's effect changes when a second
// axis flips), each with a 95 % interval (Student t over the paired differences). This is how a report answers
// "does the past term still help once smoothness is on?".
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace motionlab::report {

// One finished run of the sweep: its row label ("key=value / key=value", as grid rows are named), its seed and
// its metric values.
struct Observation {
  std::string label;
  std::int64_t seed = 0;
  std::map<std::string, double> values;
};

struct EffectValue {
  int n = 0;              // paired differences (cells x seeds)
  double mean = 0;        // mean difference
  double lo = 0, hi = 0;  // 95 % interval (n >= 2)
};

struct Effect {
  std::string axis, from, to;         // the axis and its flip (levels as written in the row labels)
  std::string by, by_from, by_to;     // interactions: the second axis and its flip; empty for main effects
  int cells = 0;                      // combinations of the other axes that had both (all four) corners
  std::vector<EffectValue> columns;   // per report column
};

struct FactorialAnalysis {
  std::vector<std::string> axes;
  std::map<std::string, std::vector<std::string>> levels;  // per axis, in the order of the rows
  std::vector<Effect> main, interactions;
};

// The analysis of a sweep whose axes are all `grid` axes (spec as stored: {"axes": [{"kind": "grid", "keys":
// [...]}, ...]}) with at least one axis of two or more levels; nullopt for any other sweep, or when a row label
// does not name every grid key once.
std::optional<FactorialAnalysis> factorial_effects(const nlohmann::json& spec, const std::vector<Observation>& runs,
                                                   const std::vector<std::string>& columns);

// The main-effects and interaction tables under the report's own (Markdown, LaTeX, HTML). Each cell reads
// "-0.0123 [-0.0200, -0.0046]" (accuracy columns in percentage points); bold where the interval excludes 0.
std::string render_factorial_markdown(const FactorialAnalysis& f, const std::vector<std::string>& columns);
std::string render_factorial_latex(const FactorialAnalysis& f, const std::vector<std::string>& columns);
std::string render_factorial_html(const FactorialAnalysis& f, const std::vector<std::string>& columns);

// 97.5 % quantile of Student's t with df degrees of freedom (the half-width factor of a 95 % interval).
double student_t_975(double df);

}  // namespace motionlab::report
