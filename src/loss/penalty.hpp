// Robust penalties rho(eps) on 3-D residuals, in a registry. Adding one is a function and one line in
// penalties(), and its line in the catalogue (config/loss_options.cpp); docs/extending.md has the diff.
#pragma once

#include <torch/types.h>

#include <functional>
#include <string>

#include "core/registry.hpp"
#include "config/loss_options.hpp"

namespace motionlab::loss {

// residual (N, 3) -> per-point penalty (N).
using PenaltyFn = std::function<torch::Tensor(const torch::Tensor& residual, const PenaltyOptions&)>;

struct Penalty {
  PenaltyFn fn;
};

const Registry<Penalty>& penalties();

// Convenience: looks the name up (InputError with the valid names if unknown) and applies it.
torch::Tensor apply_penalty(const torch::Tensor& residual, const PenaltyOptions& options);

}  // namespace motionlab::loss
