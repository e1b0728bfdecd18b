// WeakMotion-FB (the paper's section 3.2): FG points supervise the RCCD loss, the FG/BG head learns from the
// partial labels; with labels below 100 % PreSegNet, trained on them first, predicts the FG masks.
#include "data/labels.hpp"
#include "train/methods/methods.hpp"
#include "train/presegnet.hpp"

namespace motionlab::train::methods {

bool Foreground::before_motion(Context& c, const RunFolder& run) const {
  return c.cfg.data.annotation_ratio >= 1.0 || presegnet_stage(c, run);
}

std::vector<std::uint8_t> Foreground::motion_points(const Context& c, const Sample& s, int k) const {
  auto it = c.predicted_fg.find(s.entry.name);
  if (it != c.predicted_fg.end()) return it->second[std::size_t(k)];
  const auto& f = s.frame(k);
  std::vector<std::uint8_t> m(f.size(), 0);
  for (std::size_t i = 0; i < f.size(); ++i) m[i] = f.fgbg[i] == data::kFg;
  return m;
}

std::optional<std::vector<std::uint8_t>> Foreground::static_points(const Context& c, const Sample& s) const {
  auto m = motion_points(c, s, data::kCurFrame);
  for (auto& v : m) v = v == 0;
  return m;
}

std::shared_ptr<const Method> weakmotion_fb() { return std::make_shared<Foreground>(); }

}  // namespace motionlab::train::methods
