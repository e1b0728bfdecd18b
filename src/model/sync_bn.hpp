// BatchNorm whose training-mode statistics cover the whole data-parallel batch (every rank's share), so
// that N ranks with B/N samples each compute what one process computes on B: the batch mean and variance
// are summed across ranks in the forward pass, the two per-channel gradient sums in the backward pass.
// Outside a SyncBatchNorm scope (one process, evaluation, mask prediction) the networks run LibTorch's own
// BatchNorm; inside it, every training-mode BatchNorm of the networks takes this path.
#pragma once

#include <torch/torch.h>

#include <functional>

namespace motionlab::model {

// Sums a 1-D float64 tensor over the ranks, in place (every rank calls it the same number of times).
using SumAcrossRanks = std::function<void(torch::Tensor&)>;

// While alive, training-mode BatchNorm of the networks is synchronised with `sum` (process-wide: one
// training per process; the backward pass must run inside the scope too).
// `contributes` = false: this rank's batch is a stand-in (a last batch smaller than the ranks): its values
// stay out of the statistics and it gets no gradient through them.
class SyncBatchNormScope {
 public:
  explicit SyncBatchNormScope(SumAcrossRanks sum, bool contributes = true);
  ~SyncBatchNormScope();
  SyncBatchNormScope(const SyncBatchNormScope&) = delete;
  SyncBatchNormScope& operator=(const SyncBatchNormScope&) = delete;
};

// Whether a scope is active.
bool batch_norm_synchronised();

// Training-mode BatchNorm of x (N, C, ...) with statistics over every rank's x: returns the normalised x
// (in x's dtype) and updates running_mean / running_var (unbiased, over the global count) with `momentum`.
// `sum` adds the per-channel sums across ranks. Differentiable in x, weight and bias; the weight and bias
// gradients are this rank's share (the gradient all-reduce adds the shares).
torch::Tensor sync_batch_norm(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                              torch::Tensor& running_mean, torch::Tensor& running_var, double momentum, double eps,
                              const SumAcrossRanks& sum, bool contributes = true);

// The BatchNorm of a network layer: synchronised inside a scope and in training mode, else bn->forward.
template <typename BN>
torch::Tensor batch_norm_layer(BN& bn, const torch::Tensor& x);

}  // namespace motionlab::model
