// The evaluation's own noise in a claim's change: every run of both rows is scored on the same bootstrap
// draw of the split's scenes (each scene with all its cells, drawn with replacement), and the change is
// recomputed on each draw. Its standard deviation over the draws is what another test split of as many
// scenes would move the change by; the seeds' standard error is what other seeds would (docs/statistics.md).
// Both rows are scored on the same scenes, so the scenes' difficulty, common to the rows, cancels in the
// change: this is the noise a claim has, which a run's own eval_noise overstates.
#pragma once

#include <cstddef>
#include <vector>

#include "store/store.hpp"

namespace motionlab::report {

struct SceneNoise {
  bool present = false;   // every run had per-scene sums of one set of scenes (>= 2 scenes)
  std::size_t scenes = 0;
  double sd = 0;          // of the change on the claim's test scale (log of the ratio, or the difference)
};

// group: 0 static, 1 slow, 2 fast, 3 static_far. log_scale: the change is mean(log b) - mean(log a), each
// run's mean floored at 1 mm (the claims' test); else mean(b) - mean(a). Deterministic (a fixed seed).
SceneNoise scene_noise_of_change(const std::vector<std::vector<store::SceneSumRow>>& from,
                                 const std::vector<std::vector<store::SceneSumRow>>& to, int group, bool log_scale,
                                 std::size_t replicates = 1000);

// The group of a claim metric ("slow.mean" -> 1), -1 for one without per-scene sums (medians, accuracies).
int scene_group_of(const std::string& metric);

}  // namespace motionlab::report
