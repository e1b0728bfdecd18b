// The options of the Chamfer family of motion losses and the paper's named presets, torch-free: the
// experiment config (`loss.*` keys), `motionlab loss eval` and the trainer share these declarations.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "core/config/schema.hpp"
#include "core/registry.hpp"

namespace motionlab::loss {

std::vector<std::string> penalty_names();  // the catalogue's names (below)

struct PenaltyOptions {
  std::string name = "geman_mcclure";
  double scale = 1.0;   // c: residuals are measured in units of c metres (the paper: 1 m)
  double alpha = -2.0;  // shape of `barron` only
  double truncation = 3.0;  // cap of `truncated_l1` only, in units of c

  template <class V>
  void visit(V& v) {
    v("name", name, config::Rule().one_of(penalty_names()).doc("penalty (motionlab list penalty)"));
    v("scale", scale, config::Rule().greater_than(0).at_most(1000).doc("scale c in metres"));
    v("alpha", alpha, config::Rule().between(-1e6, 2).doc("barron shape (2 = L2, 1 = Charbonnier, 0 = Cauchy, "
                                                          "-2 = Geman-McClure, <= -1e6 = Welsch)"));
    v("truncation", truncation, config::Rule().greater_than(0).at_most(1e6).added_later(3.0).doc("truncated_l1: the cap, in units of c"));
  }
};

// The loss schedule: the static weight and the epochs at which the loss changes, set per experiment
// (loss.phi, loss.conf_warmup_epochs, loss.penalty_warmup_epochs) and per `loss eval` call (static_weight,
// ...), never by a preset. Declared once here; the two readers name the static weight differently.
struct LossSchedule {
  double static_weight = 0.005;   // phi: weight of the static term on BG / ground points
  int conf_warmup_epochs = 10;    // weights apply from epoch warmup + 1 on (1-based epochs) ([C])
  int penalty_warmup_epochs = 0;  // epochs 1..N train with the L1 penalty of Table 6 (b), then `penalty` (not in [P])

  template <class V>
  void visit_schedule(V& v, const char* static_key) {
    using config::Rule;
    v(static_key, static_weight, Rule().between(0, 1e6).doc("phi: weight of the static loss on background / ground points"));
    v("conf_warmup_epochs", conf_warmup_epochs, Rule().between(0, 100000).doc("epochs before confidence reweighting starts"));
    v("penalty_warmup_epochs", penalty_warmup_epochs,
      Rule().between(0, 100000).added_later(0)
          .doc("epochs 1..N train with the L1 penalty (Table 6 (b)) before the configured one (0 = off; "
               "not in the paper: a start for the redescending penalties)"));
  }
};

struct MotionLossOptions : LossSchedule {
  PenaltyOptions penalty;
  bool past_term = true;          // L_SR(P0 - F0, P-1) besides the future term
  bool reweight = true;           // multi-frame consistency weights w0, w+-1 ([P] eqs. 4-8)
  double theta2 = 0.5;            // w0 = exp(-||yf + yb||^2 / (2 theta^2)); [P] theta^2 = 0.5 -> 1 m^2
  double smooth_weight = 1.0;     // weight of L_smooth (0 = off)
  int smooth_k = 8;               // neighbours per point (excluding itself)
  double smooth_radius = 0.0;     // > 0: only neighbours within this radius (metres), at most smooth_k
  std::string combination = "paper";  // "paper": plain sum ([P]); "cvpr_ccd": [C]'s cell-count weighting

  // The options a preset fixes (everything but the schedule).
  template <class V>
  void visit_shape(V& v) {
    using config::Rule;
    v("penalty", penalty);
    v("past_term", past_term, Rule().doc("add the backward (past) Chamfer term"));
    v("reweight", reweight, Rule().doc("confidence reweighting from multi-frame consistency"));
    v("theta2", theta2, Rule().greater_than(0).at_most(1e6).doc("theta^2 of the Gaussian confidence (m^2)"));
    v("smooth_weight", smooth_weight, Rule().at_least(0).at_most(1e6).doc("weight of the smoothness term"));
    v("smooth_k", smooth_k, Rule().between(1, 64).doc("neighbours of the smoothness term"));
    v("smooth_radius", smooth_radius, Rule().at_least(0).at_most(100).doc("radius neighbourhood (0 = kNN only)"));
    v("combination", combination,
      Rule().one_of({"paper", "cvpr_ccd"}).doc("paper: plain sum; cvpr_ccd: the public CCD exactly"));
  }
  template <class V>
  void visit(V& v) {
    visit_shape(v);
    visit_schedule(v, "static_weight");
  }
};

// The penalties by name, torch-free: the names a config may give loss.penalty.name (checked with
// did-you-mean by `config show` and `sweep plan`), each with its description for `motionlab list penalty`
// and what the trainer must know of it. Each one's formula is in src/loss/penalty.cpp under the same name
// (a test checks that both hold the same names).
struct PenaltyTraits {
  // rho has an upper bound at these options: residuals of metres give almost no gradient, so a network
  // sitting at zero motion stays there (the trainer's zero-motion warning suggests an L1 start).
  std::function<bool(const PenaltyOptions&)> bounded;
};
const Registry<PenaltyTraits>& penalty_catalog();

struct LossPreset {
  MotionLossOptions options;
};
// chamfer_l2, chamfer_l1, chamfer_wl, chamfer_gm, multiframe_gm, ccd_l1, ccd_cvpr, rccd, rccd_smooth.
const Registry<LossPreset>& loss_presets();

// The shape options (visit_shape) as JSON, e.g. {"past_term": true, "penalty": {"name": ...}, ...}.
nlohmann::json shape_json(const MotionLossOptions& o);
// The preset whose shape options (as shape_json gives them) equal `shape`, or "" when none does.
std::string matching_preset(const nlohmann::json& shape);

}  // namespace motionlab::loss
