#include "train/method.hpp"

#include <torch/torch.h>

#include <chrono>

#include "config/methods.hpp"
#include "core/error.hpp"
#include "core/strings.hpp"
#include "loss/penalty.hpp"
#include "train/supervision.hpp"

namespace motionlab::train {

std::string Method::network(const config::ExperimentConfig& cfg) const {
  const auto& nets = config::method_catalog().get(cfg.method).networks;
  if (std::find(nets.begin(), nets.end(), cfg.model.name) != nets.end()) return cfg.model.name;
  throw InputError("model.name: method " + cfg.method + " trains " + join(nets, " or ") + ", the config names " +
                   cfg.model.name);
}

// The weak supervision of the paper's methods: per keyframe the points the method names (capped, seeded by
// (seed, epoch, sample, frame)), every such point of the current frame for the cell masks, the static
// term's points, the occupancy, and the FG/BG sample of the current frame when the head is trained.
Batch Method::make_batch(const Context& c, const std::vector<data::CacheEntry>& entries, int epoch) const {
  const auto t0 = std::chrono::steady_clock::now();
  Batch b;
  std::vector<torch::Tensor> bevs;
  const std::int64_t H = c.grid.size_x(), W = c.grid.size_y();
  for (const auto& e : entries) {
    const Sample s = load_sample(c, e, false);
    bevs.push_back(s.bev);
    const std::uint64_t seed = mix(mix(std::uint64_t(c.cfg.seed), std::uint64_t(epoch)), str_hash(e.name));
    loss::MotionLossSample ms;
    torch::Tensor sets[3];
    for (int k = 0; k < 3; ++k) {
      const auto idx = indices_of(motion_points(c, s, k));
      if (k == data::kCurFrame) ms.current_all = points_tensor(s.frame(k), idx);
      sets[k] = points_tensor(s.frame(k), cap_indices(idx, c.cfg.data.fg_point_cap, mix(seed, std::uint64_t(k))));
    }
    ms.past = sets[data::kPrevFrame], ms.current = sets[data::kCurFrame], ms.future = sets[data::kNextFrame];
    if (const auto st = static_points(c, s)) ms.static_points = points_tensor(s.frame(data::kCurFrame), indices_of(*st));
    ms.non_empty = non_empty_tensor(s.record.gt, H, W);
    b.motion.push_back(std::move(ms));
    if (c.seg_head) {
      auto it = c.omega.find(e.name);
      b.seg.push_back(seg_sample(c, s.frame(data::kCurFrame), c.cfg.data.seg_point_cap, mix(seed, 99),
                                 it == c.omega.end() ? 1.0 : it->second));
    }
  }
  b.bev = torch::stack(bevs);
  b.load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return b;
}

torch::Tensor Method::loss(const Context& c, const model::NetOutput& out, const Batch& b, int epoch, Terms& terms) const {
  auto ml = loss::motion_loss(out.disp, b.motion, c.motion_loss, c.grid, epoch, c.threads);
  const double w = motion_weight(c);
  torch::Tensor total = w == 1.0 ? ml.total : w * ml.total;
  for (const auto& [k, v] : ml.terms) terms[k] = v;
  terms["motion"] = ml.total.item<double>();
  if (c.seg_head && out.fgbg.defined() && !b.seg.empty()) {
    auto cls = loss::fgbg_seg_loss(out.fgbg, b.seg, c.cfg.loss.alpha_bg, c.grid);
    terms["cls"] = cls.item<double>();
    total = total + c.cfg.train.beta1 * cls;
  }
  return total;
}

EvalOutput Method::eval_output(const Context&, const model::NetOutput& out, std::int64_t n) const {
  EvalOutput e;
  e.disp = out.disp[n].contiguous();
  if (out.fgbg.defined()) e.fgbg = out.fgbg[n].contiguous();
  return e;
}

void check_experiment(const config::ResolvedExperiment& exp) {
  // The config has checked the penalty's name against the catalogue; this finds its implementation (a
  // test keeps the two equal).
  try {
    (void)loss::penalties().get(exp.config.loss.shape.penalty.name);
  } catch (const InputError& e) {
    throw InputError(std::string("loss.penalty.name: ") + e.what());
  }
  (void)method(exp.config.method).network(exp.config);
  (void)resolve_device(exp.config.runtime.device);
}

}  // namespace motionlab::train
