// Robust penalties rho(eps) on 3-D residuals, in a registry. Adding one is a function and one line in
// penalties(); see the README section "Add a loss variant".
#pragma once

#include <torch/types.h>

#include <functional>
#include <string>

#include "core/config/schema.hpp"
#include "core/registry.hpp"

namespace motionlab::loss {

struct PenaltyOptions {
  std::string name = "geman_mcclure";
  double scale = 1.0;   // c: residuals are measured in units of c metres (the paper: 1 m)
  double alpha = -2.0;  // shape of `barron` only

  template <class V>
  void visit(V& v) {
    v("name", name, config::Rule().doc("penalty (motionlab list penalty)"));
    v("scale", scale, config::Rule().greater_than(0).at_most(1000).doc("scale c in metres"));
    v("alpha", alpha, config::Rule().between(-1e6, 2).doc("barron shape (2 = L2, 1 = Charbonnier, 0 = Cauchy, "
                                                          "-2 = Geman-McClure, <= -1e6 = Welsch)"));
  }
};

// residual (N, 3) -> per-point penalty (N).
using PenaltyFn = std::function<torch::Tensor(const torch::Tensor& residual, const PenaltyOptions&)>;

struct Penalty {
  PenaltyFn fn;
};

const Registry<Penalty>& penalties();

// Convenience: looks the name up (InputError with the valid names if unknown) and applies it.
torch::Tensor apply_penalty(const torch::Tensor& residual, const PenaltyOptions& options);

}  // namespace motionlab::loss
