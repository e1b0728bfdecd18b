#include "report/scene_noise.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

namespace motionlab::report {

int scene_group_of(const std::string& metric) {
  if (metric == "static.mean") return 0;
  if (metric == "slow.mean") return 1;
  if (metric == "fast.mean") return 2;
  if (metric == "static_far.mean") return 3;
  return -1;
}

SceneNoise scene_noise_of_change(const std::vector<std::vector<store::SceneSumRow>>& from,
                                 const std::vector<std::vector<store::SceneSumRow>>& to, int group, bool log_scale,
                                 std::size_t replicates) {
  SceneNoise out;
  if (group < 0 || group > 3 || from.empty() || to.empty() || replicates < 2) return out;
  // One set of scenes for all runs, in one order (the store returns them by scene).
  const auto& first = from.front();
  if (first.size() < 2) return out;
  for (const auto* rows : {&from, &to})
    for (const auto& r : *rows) {
      if (r.size() != first.size()) return out;
      for (std::size_t i = 0; i < r.size(); ++i)
        if (r[i].scene != first[i].scene) return out;
    }
  const std::size_t S = first.size();
  const auto f = [&](double x) { return log_scale ? std::log(std::max(x, 1e-3)) : x; };
  std::vector<std::size_t> weight(S);
  std::uint64_t rng = 0x2545f4914f6cdd1dull;  // fixed: one store, one report
  const auto next = [&] {
    rng ^= rng << 13, rng ^= rng >> 7, rng ^= rng << 17;
    return rng;
  };
  const auto row_mean = [&](const std::vector<std::vector<store::SceneSumRow>>& runs, bool& ok) {
    double acc = 0;
    for (const auto& r : runs) {
      double sum = 0, count = 0;
      for (std::size_t i = 0; i < S; ++i)
        if (weight[i]) sum += double(weight[i]) * r[i].sum[group], count += double(weight[i]) * r[i].count[group];
      if (count <= 0) ok = false;
      acc += f(count > 0 ? sum / count : 0.0);
    }
    return acc / double(runs.size());
  };
  std::vector<double> changes;
  changes.reserve(replicates);
  for (std::size_t b = 0; b < replicates; ++b) {
    std::fill(weight.begin(), weight.end(), 0);
    for (std::size_t k = 0; k < S; ++k) ++weight[std::size_t(next() % S)];
    bool ok = true;
    const double c = row_mean(to, ok) - row_mean(from, ok);
    if (ok) changes.push_back(c);  // a draw without a cell of the group has no mean: left out
  }
  if (changes.size() < 2) return out;
  double mean = 0;
  for (double c : changes) mean += c;
  mean /= double(changes.size());
  double ss = 0;
  for (double c : changes) ss += (c - mean) * (c - mean);
  out.present = true;
  out.scenes = S;
  out.sd = std::sqrt(ss / double(changes.size() - 1));
  return out;
}

}  // namespace motionlab::report
