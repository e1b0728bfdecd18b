#include "eval/metrics.hpp"

#include <algorithm>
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

void Evaluator::add(const EvalSample& s) {
  ++samples_;
  if (!s.category) oracle_all_ = false;
  const std::size_t HW = std::size_t(s.H) * std::size_t(s.W);
  const int last = s.steps - 1;  // the +1 s slot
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
      if (group == 0 && s.category) {
        const float* cat = &s.category[c * 5];
        auto& src = static_sources_[std::max_element(cat, cat + 5) - cat == 0 ? 0 : 1];
        ++src.count;
        if (dx != 0.0f || dy != 0.0f) ++src.moved;
        src.error_sum += err;
        any_category_ = true;
      }
    }
  }
}

Metrics Evaluator::result() const {
  Metrics m;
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
  m.static_sources[0] = static_sources_[0];
  m.static_sources[1] = static_sources_[1];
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
  j["zero_motion"] = {{"static", zero_motion_mean[0]}, {"slow", zero_motion_mean[1]}, {"fast", zero_motion_mean[2]}};
  auto diagnostic = [&](const char* name, const Diagnostic& d) {
    if (d.present) j["diagnostics"][name] = {{"static", d.mean[0]}, {"slow", d.mean[1]}, {"fast", d.mean[2]}};
  };
  diagnostic("oracle_fgbg", oracle_fgbg);
  diagnostic("no_zeroing", no_zeroing);
  if (has_static_sources) {
    // Each source's share of the static mean: sum of its errors over all static cells.
    const double n = double(groups[0].count);
    const char* src_names[2] = {"bg", "fg"};
    for (int k = 0; k < 2; ++k) {
      const auto& s = static_sources[k];
      j["static_sources"][src_names[k]] = {
          {"count", s.count},
          {"moved_fraction", s.count ? double(s.moved) / double(s.count) : 0.0},
          {"mean", s.count ? s.error_sum / double(s.count) : 0.0},
          {"share_of_static_mean", n > 0 ? s.error_sum / n : 0.0}};
    }
  }
  if (has_accuracy) {
    j["bg_acc"] = bg_acc;
    j["fg_acc"] = fg_acc;
    j["overall_acc"] = overall_acc;
  }
  return j;
}

}  // namespace motionlab::eval
