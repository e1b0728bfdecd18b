// (torch-free, header only.) The options of one loss evaluation outside training: `motionlab loss eval KEY=VALUE ...` and the Python
// module's keyword arguments (src/python) set the same keys, with the same checks and error messages.
// The motion-loss options sit at the top level beside the grid and the epoch (penalty.name, static_weight,
// smooth_weight, ..., as `config keys` lists them under loss.*).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "config/loss_options.hpp"
#include "core/config/node.hpp"
#include "core/config/schema.hpp"
#include "data/bev_grid.hpp"

namespace motionlab::loss {

struct LossCallConfig {
  int epoch = 1;
  std::array<double, 2> x_range{-32.0, 32.0};
  std::array<double, 2> y_range{-32.0, 32.0};
  std::array<double, 3> voxel_size{0.25, 0.25, 0.4};
  double alpha_bg = 0.005;
  MotionLossOptions loss;

  template <class V>
  void visit(V& v) {
    using config::Rule;
    v("epoch", epoch, Rule().between(1, 100000).doc("1-based training epoch (decides reweighting)"));
    v("x_range", x_range, Rule().strictly_increasing());
    v("y_range", y_range, Rule().strictly_increasing());
    v("voxel_size", voxel_size, Rule().greater_than(0).at_most(10));
    v("alpha_bg", alpha_bg, Rule().at_least(0).at_most(1).doc("BG class weight of the seg loss"));
    loss.visit(v);
  }

  data::BevGrid grid() const {
    data::BevGrid g;
    g.x_range = x_range;
    g.y_range = y_range;
    g.voxel = voxel_size;
    return g;
  }
};

// `preset`'s options ("" or "fgbg_seg": the defaults), then each "key=value" of `overrides` (YAML values);
// InputError "<where>: <key>: ..." for an unknown key or a bad value, and for an unknown preset.
inline LossCallConfig loss_call_config(const std::string& preset, const std::vector<std::string>& overrides,
                                       const std::string& where) {
  LossCallConfig cfg;
  if (!preset.empty() && preset != "fgbg_seg") cfg.loss = loss_presets().get(preset).options;
  config::Node tree;
  tree.kind = config::Node::Kind::kMapping;
  for (const auto& o : overrides) config::apply_override(tree, o, where);
  config::bind_into(tree, cfg);
  return cfg;
}

}  // namespace motionlab::loss
