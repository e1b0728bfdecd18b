// The methods' shared supervision classes and their factories (registered in registry.cpp).
#pragma once

#include <memory>

#include "train/method.hpp"

namespace motionlab::train::methods {

// FG points supervise motion: PreSegNet's predicted masks when the labels are partial (its stage runs
// first), the GT FG labels at 100 %; the static term holds the rest of the current frame still.
class Foreground : public Method {
 public:
  bool before_motion(Context& c, const RunFolder& run) const override;
  std::vector<std::uint8_t> motion_points(const Context& c, const Sample& s, int k) const override;
  std::optional<std::vector<std::uint8_t>> static_points(const Context& c, const Sample& s) const override;
};

// Non-ground points (the cache's ground segmentation) supervise motion; the ground points of the current
// frame form the static term (when the segmenter found a ground plane).
class NonGround : public Method {
 public:
  std::vector<std::uint8_t> motion_points(const Context& c, const Sample& s, int k) const override;
  std::optional<std::vector<std::uint8_t>> static_points(const Context& c, const Sample& s) const override;
};

std::shared_ptr<const Method> weakmotion_fb();
std::shared_ptr<const Method> weakmotion_cvpr();
std::shared_ptr<const Method> weakmotion_ng();
std::shared_ptr<const Method> selfmotion_ng();
std::shared_ptr<const Method> raw_points();
std::shared_ptr<const Method> motionnet();

}  // namespace motionlab::train::methods
