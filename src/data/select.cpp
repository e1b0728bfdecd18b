// MotionNet's per-split sweep selection (spec section 1): which keyframes become samples, with their back
// and forward sweeps.
#include <algorithm>

#include "core/error.hpp"
#include "data/prepare.hpp"

namespace motionlab::data {

SplitRule SplitRule::of(const std::string& split) {
  if (split == "train") return {30, 20, 1, true};
  return {25, 20, 2, false};
}

std::vector<SampleSpec> select_samples(const nuscenes::Tables& t, const Splits& splits, const std::string& split) {
  const SplitRule rule = SplitRule::of(split);
  std::vector<SampleSpec> out;
  for (int scene : splits.get(split)) {
    if (scene < 0 || scene >= int(t.scenes.size())) {
      throw InputError(splits.source.string() + ": split '" + split + "' names scene " + std::to_string(scene) +
                       " but the tables have " + std::to_string(t.scenes.size()));
    }
    // The scene's keyframes in chain order.
    std::vector<int> keys;
    auto it = t.sample_index.find(t.scenes[std::size_t(scene)].first_sample_token);
    while (it != t.sample_index.end()) {
      keys.push_back(it->second);
      const auto& s = t.samples[std::size_t(it->second)];
      if (s.next.empty()) break;
      it = t.sample_index.find(s.next);
    }
    int k = 0;
    for (std::size_t i = 0; i < keys.size(); i += std::size_t(rule.keyframe_step)) {
      const auto& s = t.samples[std::size_t(keys[i])];
      if (s.lidar < 0) continue;
      SampleSpec spec;
      spec.split = split, spec.scene = scene, spec.sample = keys[i];
      int cur = s.lidar;
      bool ok = true;
      spec.back.push_back(cur);
      for (int b = 1; b < rule.back && ok; ++b) {
        cur = t.lidar[std::size_t(cur)].prev_index;
        if (cur < 0) ok = false;
        else spec.back.push_back(cur);
      }
      cur = s.lidar;
      for (int f = 0; f < rule.forward && ok; ++f) {
        cur = t.lidar[std::size_t(cur)].next_index;
        if (cur < 0) ok = false;
        else spec.forward.push_back(cur);
      }
      int after = -1;  // the sweep after the last future one, which the pair's second sequence needs
      if (ok && rule.pair_with_next) {
        after = t.lidar[std::size_t(cur)].next_index;
        ok = after >= 0;
      }
      if (ok) {  // all sweeps distinct in time (MotionNet counts distinct timestamps)
        std::vector<std::int64_t> ts;
        for (int x : spec.back) ts.push_back(t.lidar[std::size_t(x)].timestamp);
        for (int x : spec.forward) ts.push_back(t.lidar[std::size_t(x)].timestamp);
        if (after >= 0) ts.push_back(t.lidar[std::size_t(after)].timestamp);
        std::sort(ts.begin(), ts.end());
        ok = std::unique(ts.begin(), ts.end()) == ts.end();
      }
      if (!ok) continue;
      spec.k = k++;
      spec.name = std::to_string(scene) + "_" + std::to_string(spec.k);
      out.push_back(std::move(spec));
    }
  }
  return out;
}

}  // namespace motionlab::data
