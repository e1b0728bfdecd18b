// The fully supervised MotionNet (Wu et al., CVPR 2020; the paper's Table 1 upper bound), as its public
// single-sequence training has it (spec MOTIONNET-LOSSES.md): GT displacement of every future sweep, the
// cell category and the motion state from the boxes, L = L_disp + L_cls + L_state. The two-sequence
// consistency terms (L_sc, L_fg_tc, L_bg_tc) need instance maps and paired sequences the cache does not hold.
#include <torch/torch.h>

#include <chrono>

#include "eval/metrics.hpp"
#include "train/methods/methods.hpp"

namespace motionlab::train::methods {

namespace {

constexpr double kBgWeight = 0.005;      // displacement and class loss weight of background cells
constexpr double kStaticWeight = 0.005;  // state loss weight of static cells

// Moving cells of a batch's GT: |D_t| above the protocol's static threshold at some future sweep.
torch::Tensor moving_cells(const torch::Tensor& gt_disp, double t) {  // (B, S, H, W, 2) -> (B, H, W) bool
  return (gt_disp.pow(2).sum(-1) > t * t).any(1);
}

class MotionNet : public Method {
 public:
  bool trains_seg_head(const config::ExperimentConfig&, const std::string&) const override { return false; }
  // Full supervision reads no points: the weak masks are unused.
  std::vector<std::uint8_t> motion_points(const Context&, const Sample& s, int k) const override {
    return std::vector<std::uint8_t>(s.frame(k).size(), 0);
  }
  std::optional<std::vector<std::uint8_t>> static_points(const Context&, const Sample&) const override {
    return std::nullopt;
  }

  Batch make_batch(const Context& c, const std::vector<data::CacheEntry>& entries, int) const override {
    const auto t0 = std::chrono::steady_clock::now();
    Batch b;
    std::vector<torch::Tensor> bevs, disp, valid, cat, ne;
    const std::int64_t H = c.grid.size_x(), W = c.grid.size_y();
    for (const auto& e : entries) {
      Sample s = load_sample(c, e, true);
      bevs.push_back(s.bev);
      const std::int64_t S = s.gt.steps;
      auto from = [](std::vector<float>& v, std::vector<std::int64_t> shape) {
        return torch::from_blob(v.data(), shape, torch::kFloat32).clone();
      };
      disp.push_back(from(s.gt.disp, {S, H, W, 2}));
      valid.push_back(from(s.gt.valid, {S, H, W}));
      cat.push_back(from(s.gt.category, {H, W, 5}));
      ne.push_back(from(s.gt.non_empty, {H, W}));
    }
    b.bev = torch::stack(bevs);
    b.gt_disp = torch::stack(disp), b.gt_valid = torch::stack(valid), b.gt_category = torch::stack(cat);
    b.non_empty = torch::stack(ne);
    b.load_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return b;
  }

  torch::Tensor loss(const Context& c, const model::NetOutput& out, const Batch& host, int, Terms& terms) const override {
    // The dense GT on the network's device.
    const torch::Device dev = out.offsets.device();
    struct {
      torch::Tensor gt_disp, gt_valid, gt_category, non_empty;
    } b{host.gt_disp.to(dev), host.gt_valid.to(dev), host.gt_category.to(dev), host.non_empty.to(dev)};
    const torch::Tensor valid_all = b.gt_valid;
    const std::int64_t S = std::min(out.offsets.size(1) / 2, b.gt_disp.size(1));
    const torch::Tensor valid = valid_all.narrow(1, 0, S);
    const double n_valid = valid.sum().item<double>();
    if (n_valid <= 0) return {};  // an iteration without a valid GT cell is skipped
    const torch::Tensor bg = b.gt_category.argmax(-1) == 0;  // empty cells count as background
    const torch::Tensor w = torch::where(bg, torch::full_like(b.non_empty, kBgWeight), torch::ones_like(b.non_empty));
    // Displacement: SmoothL1 of the cumulative displacement on valid (cell, sweep) pairs.
    const torch::Tensor pred = model::cumulative_displacement(out.offsets).narrow(1, 0, S);  // (B, S, 2, H, W)
    const torch::Tensor gt = b.gt_disp.narrow(1, 0, S).permute({0, 1, 4, 2, 3});
    const torch::Tensor l1 = at::smooth_l1_loss(pred, gt, at::Reduction::None, 1.0).sum(2);  // (B, S, H, W)
    const torch::Tensor l_disp = (l1 * w.unsqueeze(1) * valid).sum() / n_valid;
    // Cell class and motion state: soft cross-entropy on non-empty cells.
    const double n_cells = std::max(1.0, b.non_empty.sum().item<double>());
    const torch::Tensor cat = b.gt_category.permute({0, 3, 1, 2});  // (B, 5, H, W)
    const torch::Tensor l_cls = (-(cat * torch::log_softmax(out.cell_class, 1)).sum(1) * w * b.non_empty).sum() / n_cells;
    const torch::Tensor moving = moving_cells(b.gt_disp, c.cfg.eval.static_threshold);
    const torch::Tensor logp = torch::log_softmax(out.state, 1);
    const torch::Tensor nll = -torch::where(moving, logp.select(1, 1), logp.select(1, 0));
    const torch::Tensor ws = torch::where(moving, torch::ones_like(b.non_empty), torch::full_like(b.non_empty, kStaticWeight));
    const torch::Tensor l_state = (nll * ws * b.non_empty).sum() / n_cells;
    terms["disp"] = l_disp.item<double>();
    terms["cls"] = l_cls.item<double>();
    terms["state"] = l_state.item<double>();
    return l_disp + l_cls + l_state;
  }

  // MotionNet's post-processing: the cumulative displacement at the last sweep (1 s), zeroed where the state
  // head says static; the protocol then zeroes background cells and |D| <= 0.2 m. The protocol takes a
  // 0.5 s output that it doubles, so the 1 s displacement goes in halved (exact in binary floating point).
  EvalOutput eval_output(const Context&, const model::NetOutput& out, std::int64_t n) const override {
    const torch::Tensor D = model::cumulative_displacement(out.offsets.narrow(0, n, 1))[0];  // (S, 2, H, W)
    const torch::Tensor last = D[D.size(0) - 1];
    const torch::Tensor moving = (out.state[n].argmax(0) == 1).unsqueeze(0);
    EvalOutput e;
    e.disp = (torch::where(moving, last, torch::zeros_like(last)) / eval::EvalOptions{}.extrapolate).contiguous();
    e.fgbg = out.fgbg[n].contiguous();
    return e;
  }
};

}  // namespace

std::shared_ptr<const Method> motionnet() { return std::make_shared<MotionNet>(); }

}  // namespace motionlab::train::methods
