#include "config/models.hpp"

namespace motionlab::config {

const Registry<ModelTraits>& model_catalog() {
  static const Registry<ModelTraits>* reg = [] {
    auto* r = new Registry<ModelTraits>("model");
    r->add("presegnet", "STPN_Seg + FG/BG head, single frame (stage 1 of WeakMotion-FB)", {});
    r->add("weakmotionnet", "STPN + motion head + FG/BG head (WeakMotion-FB, WeakMotion-NG)", {});
    r->add("selfmotionnet", "STPN + motion head (SelfMotion-NG)", {});
    r->add("motionnet", "STPN + cell class, motion state and 20-step motion heads (fully supervised MotionNet)", {});
    register_listing("model", [r] { return r->listing(); });
    return r;
  }();
  return *reg;
}

std::vector<std::string> model_names() { return model_catalog().names(); }

}  // namespace motionlab::config
