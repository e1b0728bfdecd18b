// Raw points (Tables 7 and 9): every point of each keyframe supervises motion, no static term; the FG/BG
// head (weakmotionnet) learns from the partial labels, or there is none (selfmotionnet).
#include "train/methods/methods.hpp"

namespace motionlab::train::methods {

namespace {

class RawPoints : public Method {
 public:
  std::vector<std::uint8_t> motion_points(const Context&, const Sample& s, int k) const override {
    return std::vector<std::uint8_t>(s.frame(k).size(), 1);
  }
  std::optional<std::vector<std::uint8_t>> static_points(const Context&, const Sample&) const override {
    return std::nullopt;
  }
};

}  // namespace

std::shared_ptr<const Method> raw_points() { return std::make_shared<RawPoints>(); }

}  // namespace motionlab::train::methods
