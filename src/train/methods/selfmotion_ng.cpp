// SelfMotion-NG (section 3.4): WeakMotion-NG's points without any label: no FG/BG head (selfmotionnet), the
// motion loss alone (not scaled by beta2).
#include "train/methods/methods.hpp"

namespace motionlab::train::methods {

namespace {

class SelfMotionNg : public NonGround {
 public:
  double motion_weight(const Context&) const override { return 1.0; }
};

}  // namespace

std::shared_ptr<const Method> selfmotion_ng() { return std::make_shared<SelfMotionNg>(); }

}  // namespace motionlab::train::methods
