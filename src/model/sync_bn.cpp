#include "model/sync_bn.hpp"

#include <atomic>

#include "core/error.hpp"

namespace motionlab::model {

namespace {

struct Active {
  SumAcrossRanks sum;
  bool contributes = true;
};
std::atomic<const Active*> g_active{nullptr};

// Per-channel sums over every dimension but 1.
std::vector<std::int64_t> reduce_dims(const torch::Tensor& x) {
  std::vector<std::int64_t> d;
  for (std::int64_t i = 0; i < x.dim(); ++i)
    if (i != 1) d.push_back(i);
  return d;
}

// Shape that broadcasts a (C) tensor against x (N, C, ...).
std::vector<std::int64_t> channel_shape(const torch::Tensor& x) {
  std::vector<std::int64_t> s(std::size_t(x.dim()), 1);
  s[1] = x.size(1);
  return s;
}

class SyncBN : public torch::autograd::Function<SyncBN> {
 public:
  // Saved: xhat (fp32), invstd (C), weight; the global count and the reducer in saved_data.
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx, const torch::Tensor& x, const torch::Tensor& weight,
                               const torch::Tensor& bias, torch::Tensor running_mean, torch::Tensor running_var,
                               double momentum, double eps, std::int64_t sum_ptr, bool contributes) {
    const auto& sum = *reinterpret_cast<const SumAcrossRanks*>(sum_ptr);
    const torch::Tensor xf = x.to(torch::kFloat32);
    const auto dims = reduce_dims(xf);
    const std::int64_t c = xf.size(1);
    // Local sums in float64 (E[x^2] - E[x]^2 cancels; float64 keeps it to ~1e-12 of the values).
    const torch::Tensor xd = xf.to(torch::kFloat64);
    torch::Tensor stats = torch::cat({xd.sum(dims), (xd * xd).sum(dims),
                                      torch::full({1}, double(xf.numel() / std::max<std::int64_t>(1, c)), torch::kFloat64)});
    if (!contributes) stats.zero_();
    sum(stats);
    const double n = stats[2 * c].item<double>();
    if (n < 2) throw RuntimeFailure("synchronised BatchNorm: fewer than 2 values per channel over all ranks");
    const torch::Tensor mean = stats.narrow(0, 0, c) / n;
    const torch::Tensor var = (stats.narrow(0, c, c) / n - mean * mean).clamp_min(0);
    const torch::Tensor invstd = (var + eps).rsqrt();
    {
      torch::NoGradGuard ng;
      running_mean.mul_(1 - momentum).add_(mean.to(running_mean.dtype()), momentum);
      running_var.mul_(1 - momentum).add_((var * (n / (n - 1))).to(running_var.dtype()), momentum);
    }
    const auto cs = channel_shape(xf);
    const torch::Tensor xhat = (xf - mean.to(torch::kFloat32).view(cs)) * invstd.to(torch::kFloat32).view(cs);
    torch::Tensor y = xhat * weight.to(torch::kFloat32).view(cs) + bias.to(torch::kFloat32).view(cs);
    ctx->save_for_backward({xhat, invstd.to(torch::kFloat32), weight});
    ctx->saved_data["n"] = n;
    ctx->saved_data["contributes"] = contributes;
    ctx->saved_data["sum"] = sum_ptr;
    ctx->saved_data["dtype"] = static_cast<std::int64_t>(x.scalar_type());
    return y.to(x.scalar_type());
  }

  static torch::autograd::tensor_list backward(torch::autograd::AutogradContext* ctx, torch::autograd::tensor_list grads) {
    const auto saved = ctx->get_saved_variables();
    const torch::Tensor& xhat = saved[0];
    const torch::Tensor& invstd = saved[1];
    const torch::Tensor& weight = saved[2];
    const double n = ctx->saved_data["n"].toDouble();
    const auto& sum = *reinterpret_cast<const SumAcrossRanks*>(ctx->saved_data["sum"].toInt());
    const auto dtype = static_cast<c10::ScalarType>(ctx->saved_data["dtype"].toInt());
    const torch::Tensor gy = grads[0].to(torch::kFloat32);
    const auto dims = reduce_dims(gy);
    const auto cs = channel_shape(gy);
    const std::int64_t c = gy.size(1);
    const bool contributes = ctx->saved_data["contributes"].toBool();
    const torch::Tensor g_bias = contributes ? gy.sum(dims) : torch::zeros({c});
    const torch::Tensor g_weight = contributes ? (gy * xhat).sum(dims) : torch::zeros({c});
    torch::Tensor both = torch::cat({g_bias, g_weight}).to(torch::kFloat64);
    sum(both);
    const torch::Tensor mean_gy = (both.narrow(0, 0, c) / n).to(torch::kFloat32).view(cs);
    const torch::Tensor mean_gy_xhat = (both.narrow(0, c, c) / n).to(torch::kFloat32).view(cs);
    const torch::Tensor gx = contributes ? (gy - mean_gy - xhat * mean_gy_xhat) * (weight.to(torch::kFloat32) * invstd).view(cs)
                                         : torch::zeros_like(gy);
    return {gx.to(dtype), g_weight.to(weight.scalar_type()), g_bias.to(weight.scalar_type()), torch::Tensor(),
            torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor(), torch::Tensor()};
  }
};

}  // namespace

SyncBatchNormScope::SyncBatchNormScope(SumAcrossRanks sum, bool contributes) {
  auto* owned = new Active{std::move(sum), contributes};
  const Active* expected = nullptr;
  if (!g_active.compare_exchange_strong(expected, owned)) {
    delete owned;
    throw RuntimeFailure("synchronised BatchNorm: a scope is already active in this process");
  }
}

SyncBatchNormScope::~SyncBatchNormScope() { delete g_active.exchange(nullptr); }

bool batch_norm_synchronised() { return g_active.load() != nullptr; }

torch::Tensor sync_batch_norm(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias,
                              torch::Tensor& running_mean, torch::Tensor& running_var, double momentum, double eps,
                              const SumAcrossRanks& sum, bool contributes) {
  return SyncBN::apply(x, weight, bias, running_mean, running_var, momentum, eps, reinterpret_cast<std::int64_t>(&sum),
                       contributes);
}

template <typename BN>
torch::Tensor batch_norm_layer(BN& bn, const torch::Tensor& x) {
  const Active* a = g_active.load();
  if (!a || !bn->is_training()) return bn->forward(x);
  const auto& o = bn->options;
  if (!o.affine() || !o.track_running_stats())
    throw RuntimeFailure("synchronised BatchNorm: only affine layers with running statistics");
  bn->num_batches_tracked += 1;
  return sync_batch_norm(x, bn->weight, bn->bias, bn->running_mean, bn->running_var, o.momentum().value(), o.eps(), a->sum,
                         a->contributes);
}

template torch::Tensor batch_norm_layer(torch::nn::BatchNorm2d&, const torch::Tensor&);
template torch::Tensor batch_norm_layer(torch::nn::BatchNorm3d&, const torch::Tensor&);

}  // namespace motionlab::model
