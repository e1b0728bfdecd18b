// WeakMotion-NG (section 3.3): the non-ground points of the ground segmentation supervise motion; the FG/BG
// head learns from one labelled frame in ten (omega, data.annotation_mode: one_frame_per_sequence).
#include "train/methods/methods.hpp"

namespace motionlab::train::methods {

std::vector<std::uint8_t> NonGround::motion_points(const Context&, const Sample& s, int k) const {
  const auto& f = s.frame(k);
  std::vector<std::uint8_t> m(f.size(), 0);
  for (std::size_t i = 0; i < f.size(); ++i) m[i] = f.ground[i] ? 0 : 1;
  return m;
}

std::optional<std::vector<std::uint8_t>> NonGround::static_points(const Context&, const Sample& s) const {
  const auto& f = s.frame(data::kCurFrame);
  std::vector<std::uint8_t> m(f.size(), 0);
  for (std::size_t i = 0; i < f.size(); ++i) m[i] = f.ground[i] != 0 && f.ground_found;
  return m;
}

std::shared_ptr<const Method> weakmotion_ng() { return std::make_shared<NonGround>(); }

}  // namespace motionlab::train::methods
