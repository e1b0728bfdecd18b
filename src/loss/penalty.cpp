#include "loss/penalty.hpp"

#include <torch/torch.h>

#include <cmath>

namespace motionlab::loss {

namespace {

// Squared norm of the residual in units of the scale: s = ||eps||^2 / c^2.
torch::Tensor scaled_sq(const torch::Tensor& r, double c) { return r.pow(2).sum(1) / (c * c); }

// [P] eq. CD: ||eps||_2^2.
torch::Tensor l2(const torch::Tensor& r, const PenaltyOptions& o) { return scaled_sq(r, o.scale); }

// ||eps||_1 (of eps / c).
torch::Tensor l1(const torch::Tensor& r, const PenaltyOptions& o) { return r.abs().sum(1) / o.scale; }

// 1 - exp(-eps^2 / 2).
torch::Tensor welsch_leclerc(const torch::Tensor& r, const PenaltyOptions& o) {
  return 1.0 - torch::exp(-0.5 * scaled_sq(r, o.scale));
}

// eps^2 / (eps^2 + 1).
torch::Tensor geman_mcclure(const torch::Tensor& r, const PenaltyOptions& o) {
  const torch::Tensor s = scaled_sq(r, o.scale);
  return s / (s + 1.0);
}

// Cauchy (Lorentzian): log(1 + eps^2 / 2). The README's worked example of a new penalty: this function and its
// line in penalties() are all it takes.
torch::Tensor cauchy(const torch::Tensor& r, const PenaltyOptions& o) { return torch::log1p(0.5 * scaled_sq(r, o.scale)); }

// min(||eps||_1, truncation) (of eps / c): L1's constant gradient up to the cap, none beyond it.
torch::Tensor truncated_l1(const torch::Tensor& r, const PenaltyOptions& o) { return (r.abs().sum(1) / o.scale).clamp_max(o.truncation); }

// Barron, "A General and Adaptive Robust Loss Function" (CVPR 2019), on x = ||eps||_2:
//   rho(x, a, c) = |a - 2| / a * (((x / c)^2 / |a - 2| + 1)^(a / 2) - 1), with its limits at a = 2, 0, -inf.
// Special cases: a = 2: 0.5 (x/c)^2 (L2); a = 1: sqrt((x/c)^2 + 1) - 1 (Charbonnier); a = 0: log(0.5 (x/c)^2 + 1)
// (Cauchy); a = -2: 2 (x/c)^2 / ((x/c)^2 + 4) (Geman-McClure); a -> -inf: 1 - exp(-0.5 (x/c)^2) (Welsch).
torch::Tensor barron(const torch::Tensor& r, const PenaltyOptions& o) {
  const double a = o.alpha;
  const torch::Tensor s = scaled_sq(r, o.scale);
  if (std::abs(a - 2.0) < 1e-9) return 0.5 * s;
  if (std::abs(a) < 1e-9) return torch::log1p(0.5 * s);
  if (a <= -1e6) return 1.0 - torch::exp(-0.5 * s);
  const double b = std::abs(a - 2.0);
  return (b / a) * (torch::pow(s / b + 1.0, a / 2.0) - 1.0);
}

}  // namespace

const Registry<Penalty>& penalties() {
  static const Registry<Penalty>* reg = [] {
    auto* r = new Registry<Penalty>("penalty");
    // The names and descriptions are the catalogue's (config/loss_options.cpp): one line there, one here.
    r->add("l2", "", {l2});
    r->add("l1", "", {l1});
    r->add("welsch_leclerc", "", {welsch_leclerc});
    r->add("geman_mcclure", "", {geman_mcclure});
    r->add("barron", "", {barron});
    r->add("cauchy", "", {cauchy});
    r->add("truncated_l1", "", {truncated_l1});
    return r;
  }();
  return *reg;
}

torch::Tensor apply_penalty(const torch::Tensor& residual, const PenaltyOptions& options) {
  return penalties().get(options.name).fn(residual, options);
}

}  // namespace motionlab::loss
