// The verdict of one claim ("row `to` has a lower static error than row `from`") from the runs of its two
// rows (docs/statistics.md):
//   - outcome model: a run no better than zero motion is *collapsed*; each row's collapse count is shown
//     and compared by Fisher's exact test, and an error claim is tested on the runs that moved;
//   - effect: errors on the logarithm of the value floored at kErrorFloor metres (the ratio of geometric
//     means), accuracies on the value (points); paired by seed where both rows have the same seeds, one
//     code version, one thread count and one CPU kind, Welch otherwise; a 95 % interval; the paper's
//     effect beside it and the ratio of the two effects;
//   - q-values (Benjamini-Hochberg) over a family of claims (a report, or the paper's claims);
//   - four verdicts: reproduced / reversed (q < 0.05, the paper's direction or the other), equivalent
//     (two one-sided tests within the margin, their q < 0.05), undecided (with the minimum detectable
//     effect and the seeds 80 % power would need); "undecided (mixed runs)" when the rows' runs come from
//     several code versions, thread counts or CPU kinds (unless mixing is allowed); pending below 2 runs;
//   - a sweep run with `--until-decided` is judged at its planned looks with alpha spending (stats.hpp).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "report/stats.hpp"

namespace motionlab::report {

inline constexpr double kErrorFloor = 1e-3;   // metres: an error below it counts as 1 mm before the logarithm
inline constexpr double kDefaultMargin = 0.10;  // equivalence: within +-10 % (ratio) or 10 % of the `from` accuracy
inline constexpr double kAlpha = 0.05;
inline constexpr double kPower = 0.8;

struct RunValue {
  std::int64_t seed = 0;
  double value = 0;
  bool collapsed = false;  // no better than zero motion (report.hpp, kAtZeroMotion)
  std::string version;     // code version of the result
  int threads = 0;         // 0: not recorded
  std::string cpu;         // CPU kind, "" when not recorded
};

struct ClaimData {
  std::vector<RunValue> from, to;  // any order; looks take each row's runs in seed order
  bool error_metric = true;        // false: an accuracy (higher is better, tested on the values)
  int expect = 0;                  // the paper's direction of to - from: -1 lower, +1 higher
  bool has_paper = false;
  double paper_from = 0, paper_to = 0;
  double margin = kDefaultMargin;
  bool power = true;  // false: skip the minimum detectable effect and the seeds needed (simulations)
};

struct Inference {
  int n_from = 0, n_to = 0;                      // runs
  int collapsed_from = 0, collapsed_to = 0;      // of them collapsed
  double collapse_p = 1;                         // Fisher's exact test of the two counts
  int used_from = 0, used_to = 0;                // runs tested (error claims: those that moved)
  std::vector<std::string> mixed;                // "code versions", "thread counts", "CPU kinds"
  bool testable = false;                         // >= 2 runs tested in each row
  bool log_scale = false;
  int expect = 0;                                // the paper's direction (ClaimData::expect)
  Difference diff;                               // on the scale of the test
  // The effect as shown: errors the ratio of geometric means (to / from) with its 95 % interval,
  // accuracies the difference in points (to - from, fractions of 1).
  double effect = 0, effect_lo = 0, effect_hi = 0;
  bool has_paper_effect = false;
  double paper_effect = 0;     // on the shown scale: ratio or difference
  double effect_share = 0;     // test-scale effect here / in the paper (1: as large; < 0: the other way)
  double p = 1, tost = 1;      // the test and the equivalence p (sequential ones with a plan)
  int looks = 0;               // with a plan: looks taken
  double margin = kDefaultMargin;
  double mde = 0;              // minimum detectable effect at the runs tested: a ratio - 1, or points
  int seeds_needed = 0;        // seeds per row for 80 % power at the paper's effect (the margin without one)
  int seeds_needed_seen = 0;   // ... at the effect seen here
  double q = 1, q_tost = 1;    // set by decide()
  // reproduced | reversed | equivalent | undecided | undecided (mixed runs) | undecided (collapsed): fewer
  // than two runs moved in a row that has two | pending: a row with fewer than two runs done
  std::string verdict;
  std::string verdict_if_allowed;  // for a mixed claim: the verdict it would have with mixing allowed
};

// Everything but q and the verdict. `plan`: the sweep's sequential plan (nullptr: one fixed look).
Inference infer(const ClaimData& claim, const SequentialPlan* plan = nullptr);

// q-values over `family` and the verdicts. A pending claim (untestable) takes no part in the q-values.
void decide(std::vector<Inference*>& family, bool allow_mixed);

// The verdict of one claim by itself (q = p): what `sweep run --until-decided` stops on.
bool decided_alone(const Inference& x);

}  // namespace motionlab::report
