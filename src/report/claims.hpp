// The paper's claims as a scoreboard: a sweep spec's `report.claims` names row-to-row comparisons the paper
// makes ("GM < L2 on static": from row (a) to row (d), metric static.mean), and the report tests each on the
// store's results: the paper's change (from the rows' `reference` numbers, an explicit `paper: {from, to}`,
// or only its direction, `expect: lower | higher`), this benchmark's change with mean +- std over seeds,
// Welch's p over the two rows' seeds and a verdict:
// For an error (a positive quantity whose claims are relative changes, and whose seed noise grows with its
// mean) the test runs on the logarithms of the per-seed values, i.e. on the ratio of the two rows; for an
// accuracy on the values themselves. The raw-scale Welch p is reported beside it.
//   reproduced       the paper's direction with p < 0.05
//   reversed         the opposite direction with p < 0.05
//   not significant  p >= 0.05
//   pending          a row with fewer than two seeds done
// Each sweep's own report carries its claims; `motionlab report` over every sweep also writes
// `<out>/paper.md`, the claims of every sweep that has some, with the counts per verdict.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "report/report.hpp"

namespace motionlab::report {

struct ClaimResult {
  std::string text, from, to, metric;
  bool has_paper = false;  // paper numbers for both rows
  double paper_from = 0, paper_to = 0;
  int expect = 0;  // the paper's direction of to - from: -1 lower, +1 higher
  Cell a, b;       // this benchmark: the `from` and the `to` row
  std::vector<std::int64_t> a_at_zero, b_at_zero;  // their seeds no better than zero motion (Row::at_zero_seeds)
  bool has_delta = false;
  double delta = 0;  // relative change (b - a) / a, or the absolute one when a is 0
  bool has_p = false;
  double p = 1;          // the test that decides (log scale for errors, see above)
  double p_raw = 1;      // Welch's p on the values themselves
  bool log_scale = false;
  std::string verdict;  // reproduced | not significant | reversed | pending
};

struct SweepClaims {
  std::string sweep, title;
  std::vector<ClaimResult> claims;
  int count(const std::string& verdict) const;
};

// The claims of a sweep as its stored spec has them (an empty list when it has none). The rows' cells come
// from `build_table` with the claims' metrics as columns. InputError for an unknown sweep.
SweepClaims evaluate_claims(const std::filesystem::path& db, const std::string& sweep);

// The spec's claims, each with one metric, validated: `report.claims` is a list of mappings with `claim`,
// `from`, `to`, `metric` or `metrics`, and optionally `paper: {from, to}` (one metric only) or `expect`.
// `labels`: the sweep's row labels (each `from` / `to` must be one). Throws InputError("<where>: <what>")
// with `where` = "report.claims[i].<key>".
std::vector<ClaimResult> parse_claims(const nlohmann::json& report, const std::vector<std::string>& labels);

// Markdown: a sweep's claims table (for its own report) and the whole scoreboard (paper.md).
std::string render_claims_markdown(const SweepClaims& c, bool heading);
std::string render_scoreboard(const std::vector<SweepClaims>& all);

}  // namespace motionlab::report
