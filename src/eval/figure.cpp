#include "eval/figure.hpp"

#include <algorithm>
#include <cmath>

namespace motionlab::eval {

std::size_t moving_cells(const EvalSample& s, const EvalOptions& opt, double moving_from) {
  const std::size_t HW = std::size_t(s.H) * std::size_t(s.W);
  const int last = s.steps - 1;
  std::size_t n = 0;
  for (int i = opt.border; i < s.H - opt.border; ++i)
    for (int j = opt.border; j < s.W - opt.border; ++j) {
      const std::size_t c = std::size_t(i) * std::size_t(s.W) + std::size_t(j);
      if (!(s.valid[std::size_t(last) * HW + c] > 0)) continue;
      const float* g = &s.gt_disp[(std::size_t(last) * HW + c) * 2];
      if (std::hypot(double(g[0]), double(g[1])) >= moving_from) ++n;
    }
  return n;
}

nlohmann::json bev_figure_data(const EvalSample& s, const std::string& sample, double cell_m, double x_min, double y_min,
                               const EvalOptions& opt) {
  const std::size_t HW = std::size_t(s.H) * std::size_t(s.W);
  const int last = s.steps - 1;
  auto cm = [](double v) { return int(std::lround(100.0 * v)); };
  nlohmann::json cells = nlohmann::json::array();
  for (int i = opt.border; i < s.H - opt.border; ++i) {
    for (int j = opt.border; j < s.W - opt.border; ++j) {
      const std::size_t c = std::size_t(i) * std::size_t(s.W) + std::size_t(j);
      if (!(s.non_empty && s.non_empty[c] > 0)) continue;
      int gt_fg = -1;
      if (s.category) {
        const float* cat = &s.category[c * 5];
        if (*std::max_element(cat, cat + 5) == 1.0f) gt_fg = int(std::max_element(cat, cat + 5) - cat) == 0 ? 0 : 1;
      }
      const int pred_fg = s.fgbg ? (s.fgbg[HW + c] > s.fgbg[c] ? 1 : 0) : -1;
      double gx = 0, gy = 0;
      if (s.valid[std::size_t(last) * HW + c] > 0) {
        const float* g = &s.gt_disp[(std::size_t(last) * HW + c) * 2];
        gx = g[0], gy = g[1];
      }
      double dx = opt.extrapolate * double(s.pred[c]), dy = opt.extrapolate * double(s.pred[HW + c]);
      if (pred_fg == 0 || std::hypot(dx, dy) <= opt.zero_below) dx = dy = 0.0;
      cells.push_back({i, j, gt_fg, pred_fg, cm(gx), cm(gy), cm(dx), cm(dy)});
    }
  }
  return {{"sample", sample},
          {"H", s.H},
          {"W", s.W},
          {"cell_m", cell_m},
          {"x_min", x_min},
          {"y_min", y_min},
          {"border", opt.border},
          {"columns", {"i", "j", "gt_fg", "pred_fg", "gt_dx_cm", "gt_dy_cm", "dx_cm", "dy_cm"}},
          {"cells", std::move(cells)}};
}

}  // namespace motionlab::eval
