// The paper's claims as a scoreboard: a sweep spec's `report.claims` names row-to-row comparisons the paper
// makes ("GM < L2 on static": from row (a) to row (d), metric static.mean), and the report decides each on
// the store's results (verdict.hpp, docs/statistics.md): the paper's change (from the rows' `reference`
// numbers, an explicit `paper: {from, to}`, or only its direction, `expect: lower | higher`), this
// benchmark's change as the ratio of geometric means (errors) or the difference in points (accuracies)
// with its 95 % interval, the collapse counts, p and q, and one of four verdicts:
//   reproduced   the paper's direction, q < 0.05
//   reversed     the other direction, q < 0.05
//   equivalent   within the margin (default +-10 %) by two one-sided tests, q < 0.05
//   undecided    none of these (with the effect the seeds can detect and the seeds 80 % power needs);
//                "undecided (mixed runs)" when the rows' runs come from several code versions, thread
//                counts or CPU kinds and mixing is not allowed (`report --allow-mixed`)
//   pending      a row with fewer than two runs to test
// q-values: Benjamini-Hochberg within a sweep's report; in paper.md within each kind of claim (the
// paper's own, this project's diagnostics, the demo), each comparison counted once.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "report/report.hpp"
#include "store/store.hpp"
#include "report/scene_noise.hpp"
#include "report/verdict.hpp"

namespace motionlab::report {

struct ClaimResult {
  std::string text, from, to, metric;
  // paper | diagnostic | demo | old-data (report.claim_kind, or the claim's `kind`); old-data: the claims of
  // the first benchmark's sweeps (docs/old-data/), kept apart from the current benchmark's counts.
  std::string kind = "diagnostic";
  bool has_paper = false;  // paper numbers for both rows
  double paper_from = 0, paper_to = 0;
  int expect = 0;  // the paper's direction of to - from: -1 lower, +1 higher
  double margin = kDefaultMargin;  // equivalence margin (the claim's `margin`)
  Cell a, b;       // this benchmark: the `from` and the `to` row
  std::vector<std::int64_t> a_at_zero, b_at_zero;  // their seeds no better than zero motion (collapsed)
  std::vector<std::string> a_runs, b_runs;          // run ids of the results tested, sorted (one comparison, one key)
  Inference inf;
  SceneNoise scene;  // the change's sd over a bootstrap of the split's scenes (all runs tested, one draw)
  std::string duplicate_of;  // paper.md: the earlier claim with the same runs and metric (this one is not counted)
  const std::string& verdict() const { return inf.verdict; }
};

struct SweepClaims {
  std::string sweep, title;
  bool sequential = false;  // run with `--until-decided`: judged at its planned looks
  std::vector<int> stages;
  std::vector<ClaimResult> claims;
  // Claims with this verdict; "undecided" counts the mixed ones too.
  int count(const std::string& verdict) const;
};

struct ClaimOptions {
  bool allow_mixed = false;  // decide claims whose rows mix code versions, thread counts or CPU kinds
};

// The claims of a sweep as its stored spec has them (an empty list when it has none), decided with the
// q-values of the sweep's own claims. InputError for an unknown sweep.
SweepClaims evaluate_claims(const std::filesystem::path& db, const std::string& sweep, const ClaimOptions& options = {});

// The spec's claims, each with one metric, validated: `report.claims` is a list of mappings with `claim`,
// `from`, `to`, `metric` or `metrics`, and optionally `paper: {from, to}` (one metric only) or `expect`,
// `kind` (paper | diagnostic | demo | old-data; default `report.claim_kind`, else diagnostic) and `margin` (the
// equivalence margin, a fraction in (0, 1)). `labels`: the sweep's row labels (each `from` / `to` must be
// one). Throws InputError("<where>: <what>") with `where` = "report.claims[i].<key>".
std::vector<ClaimResult> parse_claims(const nlohmann::json& report, const std::vector<std::string>& labels);

// Markdown: a sweep's claims table (for its own report) and the whole scoreboard (paper.md), which decides
// the claims again within each kind, across sweeps, and counts a comparison of the same runs once.
std::string render_claims_markdown(const SweepClaims& c, bool heading);

// The claims as rows of the store's table `claims` (store::Store::replace_claims; docs/results.md).
std::vector<store::ClaimRecord> claim_records(const SweepClaims& c);
std::string render_scoreboard(std::vector<SweepClaims> all, const ClaimOptions& options = {});

}  // namespace motionlab::report
