#include "config/loss_options.hpp"

#include <utility>
#include <vector>

namespace motionlab::loss {

namespace {
struct ShapeView {
  MotionLossOptions& o;
  template <class V>
  void visit(V& v) {
    o.visit_shape(v);
  }
};
}  // namespace

const Registry<PenaltyTraits>& penalty_catalog() {
  static const Registry<PenaltyTraits>* reg = [] {
    auto* r = new Registry<PenaltyTraits>("penalty");
    const auto yes = [](const PenaltyOptions&) { return true; };
    const auto no = [](const PenaltyOptions&) { return false; };
    r->add("l2", "||e||^2 (plain Chamfer; Table 6 row a)", {no});
    r->add("l1", "||e||_1 (the CVPR CCD; row b)", {no});
    r->add("welsch_leclerc", "1 - exp(-||e||^2 / 2) (row c)", {yes});
    r->add("geman_mcclure", "||e||^2 / (||e||^2 + 1), the RCCD default (rows d-i)", {yes});
    r->add("barron", "Barron's general robust penalty, shape alpha and scale c (bounded for alpha < 0)",
           {[](const PenaltyOptions& o) { return o.alpha < 0; }});
    r->add("truncated_l1", "min(||e||_1, truncation): L1 up to the cap, constant beyond (not in the paper)", {yes});
    r->add("cauchy", "log(1 + ||e||^2 / 2), Cauchy / Lorentzian (not in the paper; unbounded, its gradient vanishes)", {no});
    register_listing("penalty", [r] { return r->listing(); });
    return r;
  }();
  return *reg;
}

std::vector<std::string> penalty_names() { return penalty_catalog().names(); }

const Registry<LossPreset>& loss_presets() {
  static const Registry<LossPreset>* reg = [] {
    auto* r = new Registry<LossPreset>("loss");
    auto make = [](const char* penalty, bool past, bool reweight, bool smooth) {
      MotionLossOptions o;
      o.penalty.name = penalty;
      o.past_term = past;
      o.reweight = reweight;
      o.smooth_weight = smooth ? 1.0 : 0.0;
      return LossPreset{o};
    };
    r->add("chamfer_l2", "Table 6 (a): Chamfer-L2, future term only", make("l2", false, false, false));
    r->add("chamfer_l1", "Table 6 (b): Chamfer-L1", make("l1", false, false, false));
    r->add("chamfer_wl", "Table 6 (c): Chamfer with Welsch-Leclerc", make("welsch_leclerc", false, false, false));
    r->add("chamfer_gm", "Table 6 (d): Chamfer with Geman-McClure", make("geman_mcclure", false, false, false));
    r->add("multiframe_gm", "Table 6 (e): past + future Chamfer-GM", make("geman_mcclure", true, false, false));
    r->add("ccd_l1", "Table 6 (f): consistency-aware Chamfer, L1, paper combination", make("l1", true, true, false));
    LossPreset cvpr = make("l1", true, true, false);
    cvpr.options.combination = "cvpr_ccd";
    r->add("ccd_cvpr", "the public WeakMotion CCD exactly (L1, 1/2 factors, cell-count weighting)", cvpr);
    r->add("rccd", "Table 6 (g): robust consistency-aware Chamfer (GM)", make("geman_mcclure", true, true, false));
    r->add("rccd_smooth", "Table 6 (h): RCCD + smoothness, the paper's default", make("geman_mcclure", true, true, true));
    register_listing("loss", [r] { return r->listing(); });
    return r;
  }();
  return *reg;
}

nlohmann::json shape_json(const MotionLossOptions& o) {
  MotionLossOptions copy = o;
  ShapeView view{copy};
  return config::to_json(view, true);
}

std::string matching_preset(const nlohmann::json& shape) {
  // The presets' shapes, computed once.
  static const std::vector<std::pair<std::string, nlohmann::json>> shapes = [] {
    std::vector<std::pair<std::string, nlohmann::json>> out;
    const auto& reg = loss_presets();
    for (const auto& name : reg.names()) out.emplace_back(name, shape_json(reg.get(name).options));
    return out;
  }();
  for (const auto& [name, s] : shapes)
    if (s == shape) return name;
  return "";
}

}  // namespace motionlab::loss
