#include "model/networks.hpp"


#include <cmath>

#include "core/error.hpp"
#include "core/torch_compat.hpp"
#include "model/sync_bn.hpp"

namespace motionlab::model {

namespace F = torch::nn::functional;
using torch::nn::BatchNorm2d;
using torch::nn::Conv2d;
using torch::nn::Conv2dOptions;

int scaled(int channels, double width) { return std::max(1, int(std::lround(channels * width))); }

namespace {

Conv2d conv3x3(int in, int out, int stride = 1) { return Conv2d(Conv2dOptions(in, out, 3).stride(stride).padding(1)); }

// A 1 x 1 convolution (weight (C', C, 1, 1)) that runs on oneDNN on the CPU at any thread count.
// LibTorch's dispatcher (1.13 and 2.x) sends an fp32 CPU convolution whose kernel is 1 x 1 to its own
// im2col + BLAS path when one intra-op thread runs and the batch is under 16 ("THNN is faster
// single-threaded"); against a reference BLAS (Debian's default libblas) that path is many times slower
// than oneDNN, and it is what every one-thread sweep job ran. A dilation of 2 over a kernel of size 1
// changes no output element, and a dilated convolution is not sent there. Elsewhere: the plain call.
torch::Tensor conv1x1(const torch::Tensor& x, const torch::Tensor& weight, const torch::Tensor& bias) {
  auto o = F::Conv2dFuncOptions().bias(bias);
  if (x.device().is_cpu() && at::hasMKLDNN()) o.dilation(2);
  return F::conv2d(x, weight, o);
}

// conv -> BN -> ReLU; the ReLU works in place on the BN output (it owns it), saving a copy per layer.
// With folded weights the BN disappears into the convolution.
torch::Tensor cbr(Conv2d& c, BatchNorm2d& bn, const torch::Tensor& x, const FoldedConvs* folded) {
  if (folded) {
    auto it = folded->by_conv.find(c.get());
    if (it != folded->by_conv.end()) {
      const auto& o = c->options;
      return F::conv2d(x, it->second.first,
                       F::Conv2dFuncOptions().bias(it->second.second).stride(o.stride()).padding(1))
          .relu_();
    }
  }
  torch::Tensor y = batch_norm_layer(bn, c->forward(x));
  return y.relu_();
}

torch::Tensor up2(const torch::Tensor& x) {
  return F::interpolate(x, F::InterpolateFuncOptions().scale_factor(std::vector<double>{2.0, 2.0}).mode(torch::kNearest)
                               .recompute_scale_factor(false));
}

// Max over the temporal axis of a (B*T, C, H, W) batch.
torch::Tensor max_t(const torch::Tensor& x, std::int64_t batch) {
  const std::int64_t t = x.size(0) / batch;
  if (t == 1) return x;
  return std::get<0>(x.view({batch, t, x.size(1), x.size(2), x.size(3)}).max(1));
}

}  // namespace

Conv3DBlockImpl::Conv3DBlockImpl(int in, int out) {
  conv3d = register_module("conv3d", torch::nn::Conv3d(torch::nn::Conv3dOptions(in, out, {3, 1, 1})));
  bn3d = register_module("bn3d", torch::nn::BatchNorm3d(out));
}

torch::Tensor Conv3DBlockImpl::forward(const torch::Tensor& x, std::int64_t batch, bool as_2d) {
  const std::int64_t t = x.size(0) / batch;
  if (as_2d) {
    // out[t'] = sum_k W[:, :, k] in[t' + k]: a 1x1 convolution over the three frames stacked on channels,
    // followed by the same BatchNorm over (B, T', H, W).
    const std::int64_t t_out = t - 2, c = x.size(1);
    const torch::Tensor x5 = x.view({batch, t, c, x.size(2), x.size(3)});
    const torch::Tensor stacked = torch::cat({x5.narrow(1, 0, t_out), x5.narrow(1, 1, t_out), x5.narrow(1, 2, t_out)}, 2)
                                      .reshape({batch * t_out, 3 * c, x.size(2), x.size(3)});
    const torch::Tensor& w = conv3d->weight;  // (C', C, 3, 1, 1)
    const torch::Tensor w2 = w.permute({0, 2, 1, 3, 4}).reshape({w.size(0), 3 * c, 1, 1});
    torch::Tensor y = conv1x1(stacked, w2, conv3d->bias);
    // Data-parallel training: the same per-channel statistics over (B, T', H, W), across the ranks.
    if (is_training() && batch_norm_synchronised()) return batch_norm_layer(bn3d, y).relu_();
    if (is_training()) bn3d->num_batches_tracked += 1;
    y = F::batch_norm(y, bn3d->running_mean, bn3d->running_var,
                      F::BatchNormFuncOptions()
                          .weight(bn3d->weight)
                          .bias(bn3d->bias)
                          .training(is_training())
                          .momentum(bn3d->options.momentum().value())
                          .eps(bn3d->options.eps()));
    return y.relu_();
  }
  torch::Tensor y = x.view({batch, t, x.size(1), x.size(2), x.size(3)}).permute({0, 2, 1, 3, 4});
  y = batch_norm_layer(bn3d, conv3d->forward(y)).relu_();  // (B, C', T-2, H, W)
  y = y.permute({0, 2, 1, 3, 4}).contiguous();
  return y.view({-1, y.size(2), y.size(3), y.size(4)});
}

STPNImpl::STPNImpl(int in_channels, double w, bool temporal) : temporal_(temporal) {
  const int c32 = scaled(32, w), c64 = scaled(64, w), c128 = scaled(128, w), c256 = scaled(256, w),
            c512 = scaled(512, w);
  // Registration order of the reference: convs, BNs, the temporal blocks, then the pyramid.
  conv_pre_1 = register_module("conv_pre_1", conv3x3(in_channels, c32));
  conv_pre_2 = register_module("conv_pre_2", conv3x3(c32, c32));
  bn_pre_1 = register_module("bn_pre_1", BatchNorm2d(c32));
  bn_pre_2 = register_module("bn_pre_2", BatchNorm2d(c32));
  if (temporal) {
    conv3d_1 = register_module("conv3d_1", Conv3DBlock(c64, c64));
    conv3d_2 = register_module("conv3d_2", Conv3DBlock(c128, c128));
  }
  conv1_1 = register_module("conv1_1", conv3x3(c32, c64, 2));
  conv1_2 = register_module("conv1_2", conv3x3(c64, c64));
  conv2_1 = register_module("conv2_1", conv3x3(c64, c128, 2));
  conv2_2 = register_module("conv2_2", conv3x3(c128, c128));
  conv3_1 = register_module("conv3_1", conv3x3(c128, c256, 2));
  conv3_2 = register_module("conv3_2", conv3x3(c256, c256));
  conv4_1 = register_module("conv4_1", conv3x3(c256, c512, 2));
  conv4_2 = register_module("conv4_2", conv3x3(c512, c512));
  conv5_1 = register_module("conv5_1", conv3x3(c512 + c256, c256));
  conv5_2 = register_module("conv5_2", conv3x3(c256, c256));
  conv6_1 = register_module("conv6_1", conv3x3(c256 + c128, c128));
  conv6_2 = register_module("conv6_2", conv3x3(c128, c128));
  conv7_1 = register_module("conv7_1", conv3x3(c128 + c64, c64));
  conv7_2 = register_module("conv7_2", conv3x3(c64, c64));
  conv8_1 = register_module("conv8_1", conv3x3(c64 + c32, c32));
  conv8_2 = register_module("conv8_2", conv3x3(c32, c32));
  bn1_1 = register_module("bn1_1", BatchNorm2d(c64));
  bn1_2 = register_module("bn1_2", BatchNorm2d(c64));
  bn2_1 = register_module("bn2_1", BatchNorm2d(c128));
  bn2_2 = register_module("bn2_2", BatchNorm2d(c128));
  bn3_1 = register_module("bn3_1", BatchNorm2d(c256));
  bn3_2 = register_module("bn3_2", BatchNorm2d(c256));
  bn4_1 = register_module("bn4_1", BatchNorm2d(c512));
  bn4_2 = register_module("bn4_2", BatchNorm2d(c512));
  bn5_1 = register_module("bn5_1", BatchNorm2d(c256));
  bn5_2 = register_module("bn5_2", BatchNorm2d(c256));
  bn6_1 = register_module("bn6_1", BatchNorm2d(c128));
  bn6_2 = register_module("bn6_2", BatchNorm2d(c128));
  bn7_1 = register_module("bn7_1", BatchNorm2d(c64));
  bn7_2 = register_module("bn7_2", BatchNorm2d(c64));
  bn8_1 = register_module("bn8_1", BatchNorm2d(c32));
  bn8_2 = register_module("bn8_2", BatchNorm2d(c32));
}

torch::Tensor STPNImpl::forward(const torch::Tensor& input, std::int64_t batch) {
  // Per-frame layers run on a (B*T) batch, frame-major inside each sample, as the reference.
  torch::Tensor x = input;
  const bool as_2d = fast.temporal_2d || fast.channels_last;
  auto cbr = [this](Conv2d& c, BatchNorm2d& bn, const torch::Tensor& in) {
    return model::cbr(c, bn, in, folded);
  };
  x = cbr(conv_pre_1, bn_pre_1, x);
  x = cbr(conv_pre_2, bn_pre_2, x);  // skip x
  torch::Tensor x1 = cbr(conv1_1, bn1_1, x);
  x1 = cbr(conv1_2, bn1_2, x1);
  if (temporal_) x1 = conv3d_1->forward(x1, batch, as_2d);  // T 5 -> 3, skip x_1
  torch::Tensor x2 = cbr(conv2_1, bn2_1, x1);
  x2 = cbr(conv2_2, bn2_2, x2);
  if (temporal_) x2 = conv3d_2->forward(x2, batch, as_2d);  // T 3 -> 1, skip x_2
  torch::Tensor x3 = cbr(conv3_1, bn3_1, x2);
  x3 = cbr(conv3_2, bn3_2, x3);
  torch::Tensor x4 = cbr(conv4_1, bn4_1, x3);
  x4 = cbr(conv4_2, bn4_2, x4);
  // Decoder: every concatenation is [upsampled, skip].
  torch::Tensor x5 = cbr(conv5_1, bn5_1, torch::cat({up2(x4), x3}, 1));
  x5 = cbr(conv5_2, bn5_2, x5);
  torch::Tensor x6 = cbr(conv6_1, bn6_1, torch::cat({up2(x5), max_t(x2, batch)}, 1));
  x6 = cbr(conv6_2, bn6_2, x6);
  torch::Tensor x7 = cbr(conv7_1, bn7_1, torch::cat({up2(x6), max_t(x1, batch)}, 1));
  x7 = cbr(conv7_2, bn7_2, x7);
  torch::Tensor x8 = cbr(conv8_1, bn8_1, torch::cat({up2(x7), max_t(x, batch)}, 1));
  return cbr(conv8_2, bn8_2, x8);
}

HeadImpl::HeadImpl(int channels, int k) {
  conv1 = register_module("conv1", conv3x3(channels, channels));
  conv2 = register_module("conv2", Conv2d(Conv2dOptions(channels, k, 1)));
  bn1 = register_module("bn1", BatchNorm2d(channels));
}

torch::Tensor HeadImpl::forward(const torch::Tensor& x) {
  return conv1x1(cbr(conv1, bn1, x, folded), conv2->weight, conv2->bias);
}

torch::Tensor NetworkImpl::to_stpn_input(const torch::Tensor& bev) const {
  if (bev.dim() != 5)
    throw InputError(name_ + ": input must be (B, T, H, W, C), got " + c10::str(bev.sizes()));
  if (bev.size(1) != options_.frames || bev.size(4) != options_.height_channels)
    throw InputError(name_ + ": expected " + std::to_string(options_.frames) + " frames of " +
                     std::to_string(options_.height_channels) + " height channels, got input " + c10::str(bev.sizes()));
  if (bev.size(2) % 16 || bev.size(3) % 16)
    throw InputError(name_ + ": grid " + std::to_string(bev.size(2)) + "x" + std::to_string(bev.size(3)) +
                     " is not a multiple of 16 (four stride-2 stages)");
  const std::int64_t b = bev.size(0), t = bev.size(1);
  // (B, T, H, W, C) viewed as (B*T, C, H, W): with channels-last this is a free view of the input.
  const torch::Tensor x = bev.to(torch::kFloat32).contiguous().view({b * t, bev.size(2), bev.size(3), bev.size(4)})
                              .permute({0, 3, 1, 2});
  return fast_.channels_last ? x : x.contiguous();
}

torch::Tensor NetworkImpl::features(const torch::Tensor& bev) {
  if (fast_.fold_bn && is_training())
    throw RuntimeFailure(name_ + ": BatchNorm folding is for inference only; call set_fast_path without fold_bn "
                                 "before training");
  return stpn->forward(to_stpn_input(bev), bev.size(0));
}

void NetworkImpl::set_fast_path(const FastPath& fast) {
  fast_ = fast;
  stpn->fast = fast;
  folded_.by_conv.clear();
  if (fast.channels_last) {
    torch::NoGradGuard ng;
    for (auto& p : parameters())
      if (p.dim() == 4) p.set_data(p.contiguous(at::MemoryFormat::ChannelsLast));
  }
  const FoldedConvs* f = nullptr;
  if (fast.fold_bn) {
    torch::NoGradGuard ng;
    auto fold = [&](Conv2d& c, BatchNorm2d& bn) {
      const torch::Tensor scale = bn->weight / torch::sqrt(bn->running_var + bn->options.eps());
      torch::Tensor w = c->weight * scale.view({-1, 1, 1, 1});
      if (fast.channels_last) w = w.contiguous(at::MemoryFormat::ChannelsLast);
      const torch::Tensor b = (c->bias - bn->running_mean) * scale + bn->bias;
      folded_.by_conv[c.get()] = {w, b};
    };
    STPNImpl& s = *stpn;
    fold(s.conv_pre_1, s.bn_pre_1); fold(s.conv_pre_2, s.bn_pre_2);
    fold(s.conv1_1, s.bn1_1); fold(s.conv1_2, s.bn1_2); fold(s.conv2_1, s.bn2_1); fold(s.conv2_2, s.bn2_2);
    fold(s.conv3_1, s.bn3_1); fold(s.conv3_2, s.bn3_2); fold(s.conv4_1, s.bn4_1); fold(s.conv4_2, s.bn4_2);
    fold(s.conv5_1, s.bn5_1); fold(s.conv5_2, s.bn5_2); fold(s.conv6_1, s.bn6_1); fold(s.conv6_2, s.bn6_2);
    fold(s.conv7_1, s.bn7_1); fold(s.conv7_2, s.bn7_2); fold(s.conv8_1, s.bn8_1); fold(s.conv8_2, s.bn8_2);
    if (motion_pred) fold(motion_pred->conv1, motion_pred->bn1);
    if (FGBG_classify) fold(FGBG_classify->conv1, FGBG_classify->bn1);
    f = &folded_;
  }
  stpn->folded = f;
  if (motion_pred) motion_pred->folded = f;
  if (FGBG_classify) FGBG_classify->folded = f;
}

PreSegNetImpl::PreSegNetImpl(ModelOptions o) : NetworkImpl("presegnet", o) {
  FGBG_classify = register_module("FGBG_classify", Head(scaled(32, o.width), 2));
  stpn = register_module("stpn", STPN(o.height_channels, o.width, false));
}

NetOutput PreSegNetImpl::forward(const torch::Tensor& bev) {
  NetOutput out;
  out.fgbg = FGBG_classify->forward(features(bev));
  return out;
}

WeakMotionNetImpl::WeakMotionNetImpl(ModelOptions o) : NetworkImpl("weakmotionnet", o) {
  motion_pred = register_module("motion_pred", Head(scaled(32, o.width), 2));
  FGBG_classify = register_module("FGBG_classify", Head(scaled(32, o.width), 2));
  stpn = register_module("stpn", STPN(o.height_channels, o.width, true));
}

NetOutput WeakMotionNetImpl::forward(const torch::Tensor& bev) {
  const torch::Tensor f = features(bev);
  NetOutput out;
  out.disp = motion_pred->forward(f);
  out.fgbg = FGBG_classify->forward(f);
  return out;
}

SelfMotionNetImpl::SelfMotionNetImpl(ModelOptions o) : NetworkImpl("selfmotionnet", o) {
  motion_pred = register_module("motion_pred", Head(scaled(32, o.width), 2));
  stpn = register_module("stpn", STPN(o.height_channels, o.width, true));
}

NetOutput SelfMotionNetImpl::forward(const torch::Tensor& bev) {
  NetOutput out;
  out.disp = motion_pred->forward(features(bev));
  return out;
}

MotionNetImpl::MotionNetImpl(ModelOptions o) : NetworkImpl("motionnet", o) {
  const int ch = scaled(32, o.width);
  motion_pred = register_module("motion_pred", Head(ch, 2 * o.future_steps));
  cell_classify = register_module("cell_classify", Head(ch, 5));
  state_classify = register_module("state_classify", Head(ch, 2));
  stpn = register_module("stpn", STPN(o.height_channels, o.width, true));
}

torch::Tensor cumulative_displacement(const torch::Tensor& offsets) {
  const auto sizes = offsets.sizes();
  return offsets.view({sizes[0], sizes[1] / 2, 2, sizes[2], sizes[3]}).cumsum(1);
}

NetOutput MotionNetImpl::forward(const torch::Tensor& bev) {
  const torch::Tensor f = features(bev);
  NetOutput out;
  out.offsets = motion_pred->forward(f);
  out.cell_class = cell_classify->forward(f);
  out.state = state_classify->forward(f);
  const std::int64_t S = out.offsets.size(1) / 2;
  out.disp = cumulative_displacement(out.offsets).select(1, std::max<std::int64_t>(S / 2, 1) - 1);
  out.fgbg = torch::stack({out.cell_class.select(1, 0), std::get<0>(out.cell_class.narrow(1, 1, 4).max(1))}, 1);
  return out;
}

const Registry<ModelEntry>& models() {
  static const Registry<ModelEntry>* reg = [] {
    auto* r = new Registry<ModelEntry>("model");  // names and descriptions: config/models.cpp
    r->add("presegnet", "", {[](const ModelOptions& o) -> Network { return std::make_shared<PreSegNetImpl>(o); }, false});
    r->add("weakmotionnet", "", {[](const ModelOptions& o) -> Network { return std::make_shared<WeakMotionNetImpl>(o); }, true});
    r->add("selfmotionnet", "", {[](const ModelOptions& o) -> Network { return std::make_shared<SelfMotionNetImpl>(o); }, true});
    r->add("motionnet", "", {[](const ModelOptions& o) -> Network { return std::make_shared<MotionNetImpl>(o); }, true});
    return r;
  }();
  return *reg;
}

Network make_network(const std::string& name, ModelOptions options) {
  const ModelEntry& e = models().get(name);
  if (!e.temporal) options.frames = 1;
  if (e.temporal && options.frames != 5)
    throw InputError(name + ": the STPN's two temporal convolutions need 5 input frames, got " +
                     std::to_string(options.frames));
  Network net = e.make(options);
  net->set_fast_path(FastPath{});
  return net;
}

std::int64_t parameter_count(const torch::nn::Module& m) {
  std::int64_t n = 0;
  for (const auto& p : m.parameters()) n += p.numel();
  return n;
}

NetOutput forward_in_precision(NetworkImpl& net, const torch::Tensor& bev, bool bf16) {
  if (!bf16) return net.forward(bev);
  NetOutput out;
  {
    compat::Bf16Autocast guard(bev.device().type());
    out = net.forward(bev);
  }
  for (torch::Tensor* t : {&out.disp, &out.fgbg, &out.offsets, &out.cell_class, &out.state})
    if (t->defined()) *t = t->to(torch::kFloat32);
  return out;
}

}  // namespace motionlab::model
