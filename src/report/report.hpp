// Paper-style tables rendered from the results store only: rows = the sweep's rows in spec order, columns
// = the chosen metrics as mean +- std over seeds with n, the paper's numbers side by side, the relative
// change to the baseline row ("-61%", as in the paper's Table 6), the best value per column marked; for a
// sweep of `grid` axes also each axis's main effect and the two-way interactions (factorial.hpp).
// Markdown, LaTeX (booktabs) and one self-contained HTML file with inline SVG charts.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "report/factorial.hpp"
#include "report/figures.hpp"

namespace motionlab::report {

struct Cell {
  int n = 0;
  double mean = 0, std = 0;
  std::vector<double> values;  // per run, in seed order
  bool has_paper = false;
  double paper = 0;
  bool has_delta = false;
  double delta = 0;  // relative change to the baseline row
  bool has_p = false;  // both this row and the baseline have >= 2 seeds
  double p = 1;        // Welch's t-test of this row's seeds against the baseline's (two-sided)
  bool best = false;
};

struct Row {
  std::string label;
  int runs = 0, done = 0;
  bool calibration = false;  // a reference row computed from the runs' metrics (report.calibration), no runs of its own
  std::vector<Cell> cells;
  // Seeds whose slow and fast errors are no better than their zero-motion score (within kAtZeroMotion):
  // a run that learned nothing of the moving objects makes a row bimodal and its mean misleading.
  std::vector<std::int64_t> at_zero_seeds;
};

// A run is "no better than zero motion" when its slow and fast mean errors are both at least this share of the same
// cells' zero-motion errors (metrics.json `zero_motion`).
inline constexpr double kAtZeroMotion = 0.9;
// That rule on a run's slow and fast means and its zero-motion scores (false when a score is missing: NaN).
inline bool no_better_than_zero_motion(double slow, double fast, double zero_slow, double zero_fast) {
  return zero_slow > 0 && zero_fast > 0 && slow >= kAtZeroMotion * zero_slow && fast >= kAtZeroMotion * zero_fast;
}

struct Table {
  std::string sweep, title, split, baseline;
  std::vector<std::string> columns;  // metric names, e.g. static.mean, fg_acc
  std::vector<Row> rows;
  std::vector<std::string> notes;
  std::vector<Figure> figures;  // rendered by render_figures; linked (md) or inlined (html)
  std::optional<FactorialAnalysis> factorial;  // grid sweeps: main effects and two-way interactions
  std::string claims_markdown;                 // the sweep's claims (claims.hpp), rendered by write_reports
  // CPU kind (provenance cpu.kind, "" for results recorded before it was) -> results of the table's runs.
  std::map<std::string, int> cpu_kinds;
  // The recipe's deviations from the paper that the table's runs carry (e.g. an L1 start), per setting the
  // rows that have it; empty when none does.
  std::vector<std::string> deviations;
  // Median over the table's runs of the evaluation noise (eval_noise.*: a bootstrap over the split's
  // scenes), where the runs record it.
  std::map<std::string, double> eval_noise;
  int eval_scenes = 0;
};

// "Recipe: ..." and "Evaluation noise: ..." lines of a table's header; empty without deviations or noise.
std::string recipe_note(const Table& t);
std::string eval_noise_note(const Table& t);

// One line naming the CPU kind of the table's results, and every kind with its count when they are mixed
// (results of two CPU kinds differ by about the seed noise); empty when no result records its CPU (the
// archived runs of before 2026-12-19), so those reports read as before.
std::string cpu_note(const Table& t);

constexpr double kSignificance = 0.05;  // Welch's p below this: a change beyond the seed noise

bool higher_is_better(const std::string& metric);          // accuracies; errors are lower-is-better

// Welch's two-sided p of the change from row `from` to row `to` (both n >= 2). For an error whose per-seed
// values are all positive the test runs on their logarithms (the ratio of the rows: an error's seed noise
// grows with its mean) and *log_scale is set; otherwise on the values.
double change_p(const Cell& from, const Cell& to, const std::string& metric, bool* log_scale = nullptr);
std::string num(double v, const std::string& metric);      // "0.1234" or "93.1%"
std::string pm(const Cell& c, const std::string& metric);  // "0.1234 ± 0.0100"; "-" without values

// InputError when the database has no such sweep. `version` empty: each run's newest result; else the
// results of that code version only. `columns` empty: the spec's report columns.
Table build_table(const std::filesystem::path& db, const std::string& sweep, const std::string& version = "",
                  const std::vector<std::string>& columns = {});

std::string render_markdown(const Table& t);
// One line naming the rows' runs no better than zero motion (Row::at_zero_seeds); empty when there are none.
std::string at_zero_note(const Table& t);
std::string render_latex(const Table& t);
std::string render_html(const Table& t);

// Writes <out>/<sweep>.{md,tex,html} for the given formats (every sweep when `sweep` is empty); returns
// the files written. With a gnuplot executable, the figures are rendered first (figures.hpp) and the
// markdown links their PNGs, the HTML inlines their SVGs; with none, the tables come alone. allow_mixed:
// claims over runs of several code versions, thread counts or CPU kinds are decided anyway (claims.hpp).
std::vector<std::filesystem::path> write_reports(const std::filesystem::path& db, const std::string& sweep,
                                                 const std::vector<std::string>& formats, const std::filesystem::path& out,
                                                 const std::string& gnuplot = "", bool allow_mixed = false);

}  // namespace motionlab::report
