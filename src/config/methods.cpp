#include "config/methods.hpp"

namespace motionlab::config {

namespace {

Registry<MethodTraits>& catalog() {
  static Registry<MethodTraits>* reg = [] {
    auto* r = new Registry<MethodTraits>("method");
    r->add("weakmotion_fb",
           "WeakMotion-FB: PreSegNet FG masks (GT masks at 100%) supervise RCCD; FG/BG head (selfmotionnet: without it)",
           {{"weakmotionnet", "selfmotionnet"}, true});
    r->add("weakmotion_cvpr", "the CVPR'23 WeakMotion: FB's supervision with the public CCD (use loss.preset=ccd_cvpr)",
           {{"weakmotionnet", "selfmotionnet"}, true});
    r->add("weakmotion_ng", "WeakMotion-NG: RANSAC non-ground points supervise motion; seg head from one frame in 10",
           {{"weakmotionnet"}, false});
    r->add("selfmotion_ng", "SelfMotion-NG: non-ground points, no labels, no seg head", {{"selfmotionnet"}, false});
    r->add("raw_points", "every point supervises motion (Tables 7 and 9; seg head when the model has one)",
           {{"weakmotionnet", "selfmotionnet"}, false});
    r->add("motionnet",
           "fully supervised MotionNet (Table 1's upper bound): GT motion, cell class and motion state from the boxes",
           {{"motionnet"}, false});
    register_listing("method", [r] { return r->listing(); });
    return r;
  }();
  return *reg;
}

}  // namespace

const Registry<MethodTraits>& method_catalog() { return catalog(); }

void add_method_to_catalog(const std::string& name, const std::string& description, const MethodTraits& traits) {
  catalog().add(name, description, traits);
}

}  // namespace motionlab::config
