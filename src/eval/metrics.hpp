// The evaluation protocol of the reference code (spec section 9): the 0.5 s output doubled to 1 s, cells
// predicted BG or moving <= 0.2 m zeroed, static = GT motion <= 0.01 m at every future sweep, slow / fast
// by the 1 s GT displacement in [0, 5) / [5, 20) m, valid cells at +1 s inside the 8-cell border, errors
// pooled over all cells of all samples (mean, median), FG/BG accuracy from one pooled confusion matrix.
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <vector>

namespace motionlab::eval {

struct EvalOptions {
  int border = 8;                  // ROI: rows and columns border .. size - border - 1
  double zero_below = 0.2;         // |D_1s| <= this is zeroed (m)
  double static_threshold = 0.01;  // per future sweep (m)
  double fast_from = 5.0, fast_to = 20.0;
  double extrapolate = 2.0;        // 0.5 s output -> 1 s
  int near_moving_cells = 4;       // diagnostic only: "near a moving object" = within this Chebyshev distance
};

// Dense arrays of one sample, row-major. fgbg may be null (no segmentation head: only the 0.2 m rule).
struct EvalSample {
  int steps = 20, H = 0, W = 0;
  const float* gt_disp = nullptr;    // (steps, H, W, 2)
  const float* valid = nullptr;      // (steps, H, W), > 0 = valid
  const float* pred = nullptr;       // (2, H, W), the 0.5 s output
  const float* fgbg = nullptr;       // (2, H, W) logits, channel 0 = BG
  const float* category = nullptr;   // (H, W, 5)
  const float* non_empty = nullptr;  // (H, W)
  int scene = -1;                    // the sample's scene, for the bootstrap over scenes (-1: each sample alone)
};

struct GroupStats {
  std::size_t count = 0;
  double mean = 0, median = 0;
};

// Where the static error comes from: static cells split by their GT category (argmax; 0 = BG), with the
// share of cells whose prediction survived the zeroing ("moved") and their mean error.
struct StaticSource {
  std::size_t count = 0, moved = 0;
  double error_sum = 0;
};

// Diagnostics beside the protocol, from the same cells: the mean errors when the background is zeroed by
// the GT categories instead of the predicted FG/BG map (an oracle head), and when it is not zeroed at all
// (the motion head alone; the 0.2 m rule still applies). They separate what the motion supervision does
// to static cells from what the segmentation head hides or exposes.
struct Diagnostic {
  bool present = false;
  double mean[3] = {0, 0, 0};  // static, slow, fast
};

// The evaluation's own noise: the relative standard deviation of each pooled mean over bootstrap
// replicates of the test split's scenes (drawn with replacement; each scene keeps all its cells).
struct EvalNoise {
  std::size_t scenes = 0, replicates = 0;
  double relative_sd[4] = {0, 0, 0, 0};  // static, slow, fast, static_far
};

// One scene's error sums and cell counts (static, slow, fast, static_far): what a bootstrap over the split's
// scenes resamples. The report draws the same scenes for every run of a claim (report/scene_noise.hpp).
struct SceneSum {
  std::int64_t scene = -1;  // the sample's scene, or -1 - sample index where it is unknown
  double sum[4] = {0, 0, 0, 0};
  std::size_t count[4] = {0, 0, 0, 0};
};

struct Metrics {
  GroupStats groups[3];  // static, slow, fast
  // Static cells farther than EvalOptions::near_moving_cells (Chebyshev, 1 m at 0.25 m) from every cell
  // that moves: the background away from the objects' edges, which the static mean mostly is not.
  GroupStats static_far;
  EvalNoise noise;
  std::vector<SceneSum> scenes;  // per scene, by scene
  Diagnostic oracle_fgbg, no_zeroing;
  bool has_static_sources = false;
  // [0] BG-category cells, [1] FG-category cells (parked objects); [2] the BG cells of [0] within
  // EvalOptions::near_moving_cells of a cell that moves (GT): where object motion bleeds into the background.
  StaticSource static_sources[3];
  double zero_motion_mean[3] = {0, 0, 0};  // the same cells scored for a predictor of zero motion
  int near_moving_cells = 0;               // EvalOptions::near_moving_cells of static_sources[2]
  bool has_accuracy = false;
  double bg_acc = 0, fg_acc = 0, overall_acc = 0;
  std::size_t bg_total = 0, fg_total = 0;
  nlohmann::json to_json() const;
};

class Evaluator {
 public:
  explicit Evaluator(EvalOptions options = {}) : opt_(options) {}
  void add(const EvalSample& s);
  Metrics result(std::size_t bootstrap_replicates = 1000) const;
  std::size_t samples() const { return samples_; }

 private:
  EvalOptions opt_;
  std::vector<double> errors_[3], errors_far_;
  std::map<std::int64_t, SceneSum> scenes_;  // key: the scene, or -1 - sample index where it is unknown
  double zero_sum_[3] = {0, 0, 0};  // errors of the zero-motion predictor, for reference
  double oracle_sum_[3] = {0, 0, 0}, unzeroed_sum_[3] = {0, 0, 0};  // the diagnostics' error sums
  bool oracle_all_ = true;  // every sample had a category map
  StaticSource static_sources_[3];
  bool any_category_ = false;
  std::vector<std::uint8_t> moving_, near_;  // per-sample scratch: GT moving cells and their neighbourhood
  std::uint64_t confusion_[2][2] = {{0, 0}, {0, 0}};  // [gt][pred], 0 = BG
  bool any_fgbg_ = false;
  std::size_t samples_ = 0;
};

// numpy's median (linear interpolation between the two middle values).
double median_of(std::vector<double> v);

}  // namespace motionlab::eval
