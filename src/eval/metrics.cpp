#include "eval/metrics.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

namespace motionlab::eval {

double median_of(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t n = v.size(), h = n / 2;
  std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(h), v.end());
  const double hi = v[h];
  if (n % 2 == 1) return hi;
  const double lo = *std::max_element(v.begin(), v.begin() + std::ptrdiff_t(h));
  return lo + 0.5 * (hi - lo);
}

// near[c] = 1 where a moving cell lies within r cells (Chebyshev): a row pass, then a column pass, each a
// sliding count over the window.
void dilate(const std::vector<std::uint8_t>& moving, int H, int W, int r, std::vector<std::uint8_t>& near) {
  std::vector<std::uint8_t> rows(moving.size(), 0);
  for (int i = 0; i < H; ++i) {
    const std::uint8_t* m = &moving[std::size_t(i) * std::size_t(W)];
    int count = 0;
    for (int j = 0; j < std::min(r, W); ++j) count += m[j];
    for (int j = 0; j < W; ++j) {
      if (j + r < W) count += m[j + r];
      if (j - r - 1 >= 0) count -= m[j - r - 1];
      rows[std::size_t(i) * std::size_t(W) + std::size_t(j)] = count > 0;
    }
  }
  near.assign(moving.size(), 0);
  for (int j = 0; j < W; ++j) {
    int count = 0;
    for (int i = 0; i < std::min(r, H); ++i) count += rows[std::size_t(i) * std::size_t(W) + std::size_t(j)];
    for (int i = 0; i < H; ++i) {
      if (i + r < H) count += rows[std::size_t(i + r) * std::size_t(W) + std::size_t(j)];
      if (i - r - 1 >= 0) count -= rows[std::size_t(i - r - 1) * std::size_t(W) + std::size_t(j)];
      near[std::size_t(i) * std::size_t(W) + std::size_t(j)] = count > 0;
    }
  }
}

void Evaluator::add(const EvalSample& s) {
  ++samples_;
  if (!s.category) oracle_all_ = false;
  const std::size_t HW = std::size_t(s.H) * std::size_t(s.W);
  const int last = s.steps - 1;  // the +1 s slot
  const std::int64_t key = s.scene >= 0 ? std::int64_t(s.scene) : -1 - std::int64_t(samples_);
  SceneSum& scene = scenes_[key];
  scene.scene = key;
  {  // the cells whose GT moves at some sweep (any cell: a neighbour may lie outside the ROI)
    moving_.assign(HW, 0);
    const float t2 = float(opt_.static_threshold * opt_.static_threshold);
    std::uint8_t* mv = moving_.data();
    for (int n = 0; n < s.steps; ++n) {  // branch-free, step-major: the compiler vectorises it
      const float* g = &s.gt_disp[std::size_t(n) * HW * 2];
      for (std::size_t c = 0; c < HW; ++c) mv[c] |= std::uint8_t(g[2 * c] * g[2 * c] + g[2 * c + 1] * g[2 * c + 1] > t2);
    }
    dilate(moving_, s.H, s.W, opt_.near_moving_cells, near_);
  }
  for (int i = opt_.border; i < s.H - opt_.border; ++i) {
    for (int j = opt_.border; j < s.W - opt_.border; ++j) {
      const std::size_t c = std::size_t(i) * std::size_t(s.W) + std::size_t(j);
      // FG/BG accuracy: non-empty cells with a hard (one-hot) GT category.
      if (s.fgbg && s.category && s.non_empty && s.non_empty[c] > 0) {
        const float* cat = &s.category[c * 5];
        const float mx = *std::max_element(cat, cat + 5);
        if (mx == 1.0f) {
          const int gt = int(std::max_element(cat, cat + 5) - cat) == 0 ? 0 : 1;
          const int pred = s.fgbg[HW + c] > s.fgbg[c] ? 1 : 0;
          ++confusion_[gt][pred];
          any_fgbg_ = true;
        }
      }
      if (!(s.valid[std::size_t(last) * HW + c] > 0)) continue;
      bool is_static = true;
      for (int n = 0; n < s.steps && is_static; ++n) {
        const float* g = &s.gt_disp[(std::size_t(n) * HW + c) * 2];
        if (std::hypot(double(g[0]), double(g[1])) > opt_.static_threshold) is_static = false;
      }
      const float* g = &s.gt_disp[(std::size_t(last) * HW + c) * 2];
      const double L = std::hypot(double(g[0]), double(g[1]));
      int group;
      if (is_static) group = 0;
      else if (L < opt_.fast_from) group = 1;
      else if (L < opt_.fast_to) group = 2;
      else continue;
      float dx = float(opt_.extrapolate) * s.pred[c], dy = float(opt_.extrapolate) * s.pred[HW + c];
      if (std::hypot(double(dx), double(dy)) <= opt_.zero_below) dx = dy = 0.0f;
      // The diagnostics: no background zeroing, and zeroing by the GT category (argmax, 0 = BG).
      const double err_unzeroed = std::hypot(double(g[0]) - double(dx), double(g[1]) - double(dy));
      unzeroed_sum_[group] += err_unzeroed;
      if (s.category) {
        const float* cat = &s.category[c * 5];
        oracle_sum_[group] += std::max_element(cat, cat + 5) - cat == 0 ? L : err_unzeroed;
      }
      const bool bg = s.fgbg && !(s.fgbg[HW + c] > s.fgbg[c]);
      if (bg) dx = dy = 0.0f;
      zero_sum_[group] += L;
      const double err = bg ? L : err_unzeroed;
      errors_[group].push_back(err);
      scene.sum[group] += err, ++scene.count[group];
      if (group == 0 && !near_[c]) {
        errors_far_.push_back(err);
        scene.sum[3] += err, ++scene.count[3];
      }
      if (group == 0 && s.category) {
        const float* cat = &s.category[c * 5];
        const bool bg_cell = std::max_element(cat, cat + 5) - cat == 0;
        const bool moved = dx != 0.0f || dy != 0.0f;
        for (int k : {bg_cell ? 0 : 1, bg_cell && near_[c] ? 2 : -1}) {
          if (k < 0) continue;
          auto& src = static_sources_[k];
          ++src.count;
          if (moved) ++src.moved;
          src.error_sum += err;
        }
        any_category_ = true;
      }
    }
  }
}

namespace {

// scenes[i] = the error sums of static, slow, fast, static_far, then their cell counts.
EvalNoise bootstrap_noise(const std::vector<std::array<double, 8>>& scenes, std::size_t replicates) {
  EvalNoise n;
  n.scenes = scenes.size();
  if (scenes.size() < 2 || replicates < 2) return n;
  n.replicates = replicates;
  std::uint64_t rng = 0x9e3779b97f4a7c15ull;  // fixed: the same metrics give the same noise
  auto next = [&] {  // splitmix64
    std::uint64_t z = (rng += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  };
  std::vector<double> means[4];  // two passes for the variance: no cancellation when the scenes agree
  for (std::size_t r = 0; r < replicates; ++r) {
    double sum[4] = {0, 0, 0, 0}, count[4] = {0, 0, 0, 0};
    for (std::size_t i = 0; i < scenes.size(); ++i) {
      const auto& sc = scenes[std::size_t(next() % scenes.size())];
      for (int g = 0; g < 4; ++g) sum[g] += sc[std::size_t(g)], count[g] += sc[std::size_t(4 + g)];
    }
    for (int g = 0; g < 4; ++g)
      if (count[g] > 0) means[g].push_back(sum[g] / count[g]);
  }
  for (int g = 0; g < 4; ++g) {
    const auto& v = means[g];
    if (v.size() < 2) continue;
    const double mean = std::accumulate(v.begin(), v.end(), 0.0) / double(v.size());
    double ss = 0;
    for (double x : v) ss += (x - mean) * (x - mean);
    n.relative_sd[g] = mean > 0 ? std::sqrt(ss / double(v.size() - 1)) / mean : 0.0;
  }
  return n;
}

}  // namespace

Metrics Evaluator::result(std::size_t bootstrap_replicates) const {
  Metrics m;
  m.static_far.count = errors_far_.size();
  m.static_far.mean =
      errors_far_.empty() ? 0.0 : std::accumulate(errors_far_.begin(), errors_far_.end(), 0.0) / double(errors_far_.size());
  m.static_far.median = median_of(errors_far_);
  std::vector<std::array<double, 8>> per_scene;
  for (const auto& [key, sc] : scenes_) {
    std::array<double, 8> a{};
    for (int g = 0; g < 4; ++g) a[std::size_t(g)] = sc.sum[g], a[std::size_t(4 + g)] = double(sc.count[g]);
    per_scene.push_back(a);
    m.scenes.push_back(sc);
  }
  m.noise = bootstrap_noise(per_scene, bootstrap_replicates);
  for (int k = 0; k < 3; ++k) {
    const auto& e = errors_[k];
    m.groups[k].count = e.size();
    m.groups[k].mean = e.empty() ? 0.0 : std::accumulate(e.begin(), e.end(), 0.0) / double(e.size());
    m.groups[k].median = median_of(e);
    m.zero_motion_mean[k] = e.empty() ? 0.0 : zero_sum_[k] / double(e.size());
    m.no_zeroing.mean[k] = e.empty() ? 0.0 : unzeroed_sum_[k] / double(e.size());
    m.oracle_fgbg.mean[k] = e.empty() ? 0.0 : oracle_sum_[k] / double(e.size());
  }
  m.no_zeroing.present = samples_ > 0;
  m.oracle_fgbg.present = samples_ > 0 && oracle_all_;
  m.has_static_sources = any_category_;
  m.near_moving_cells = opt_.near_moving_cells;
  for (int k = 0; k < 3; ++k) m.static_sources[k] = static_sources_[k];
  if (any_fgbg_) {
    m.has_accuracy = true;
    m.bg_total = confusion_[0][0] + confusion_[0][1];
    m.fg_total = confusion_[1][0] + confusion_[1][1];
    m.bg_acc = m.bg_total ? double(confusion_[0][0]) / double(m.bg_total) : 0.0;
    m.fg_acc = m.fg_total ? double(confusion_[1][1]) / double(m.fg_total) : 0.0;
    const double total = double(m.bg_total + m.fg_total);
    m.overall_acc = total > 0 ? double(confusion_[0][0] + confusion_[1][1]) / total : 0.0;
  }
  return m;
}

nlohmann::json Metrics::to_json() const {
  nlohmann::json j;
  const char* names[3] = {"static", "slow", "fast"};
  for (int k = 0; k < 3; ++k) {
    j[names[k]] = {{"count", groups[k].count}, {"mean", groups[k].mean}, {"median", groups[k].median}};
  }
  j["static_far"] = {{"count", static_far.count}, {"mean", static_far.mean}, {"median", static_far.median},
                     {"beyond_cells", near_moving_cells}};
  if (noise.replicates > 0) {
    j["eval_noise"] = {{"scenes", noise.scenes}, {"replicates", noise.replicates}};
    const char* noise_names[4] = {"static", "slow", "fast", "static_far"};
    for (int k = 0; k < 4; ++k) j["eval_noise"][noise_names[k]] = noise.relative_sd[k];
  }
  if (!scenes.empty()) {
    // Each scene as [scene, 4 error sums, 4 cell counts] in the order of "groups".
    nlohmann::json rows = nlohmann::json::array();
    for (const SceneSum& sc : scenes)
      rows.push_back({sc.scene, sc.sum[0], sc.sum[1], sc.sum[2], sc.sum[3], sc.count[0], sc.count[1], sc.count[2], sc.count[3]});
    j["scene_sums"] = {{"groups", {"static", "slow", "fast", "static_far"}}, {"scenes", std::move(rows)}};
  }
  j["zero_motion"] = {{"static", zero_motion_mean[0]}, {"slow", zero_motion_mean[1]}, {"fast", zero_motion_mean[2]}};
  auto diagnostic = [&](const char* name, const Diagnostic& d) {
    if (d.present) j["diagnostics"][name] = {{"static", d.mean[0]}, {"slow", d.mean[1]}, {"fast", d.mean[2]}};
  };
  diagnostic("oracle_fgbg", oracle_fgbg);
  diagnostic("no_zeroing", no_zeroing);
  if (has_static_sources) {
    // Each source's share of the static mean: sum of its errors over all static cells.
    const double n = double(groups[0].count);
    // "bg_near_moving" is the part of "bg" near a moving object; "bg" + "fg" make the static mean.
    const char* src_names[3] = {"bg", "fg", "bg_near_moving"};
    for (int k = 0; k < 3; ++k) {
      const auto& s = static_sources[k];
      j["static_sources"][src_names[k]] = {
          {"count", s.count},
          {"moved_fraction", s.count ? double(s.moved) / double(s.count) : 0.0},
          {"mean", s.count ? s.error_sum / double(s.count) : 0.0},
          {"share_of_static_mean", n > 0 ? s.error_sum / n : 0.0}};
    }
    j["static_sources"]["bg_near_moving"]["within_cells"] = near_moving_cells;
  }
  if (has_accuracy) {
    j["bg_acc"] = bg_acc;
    j["fg_acc"] = fg_acc;
    j["overall_acc"] = overall_acc;
  }
  return j;
}

}  // namespace motionlab::eval
