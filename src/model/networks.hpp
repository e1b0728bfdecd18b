// The networks of the paper on MotionNet's spatio-temporal pyramid (STPN) backbone: PreSegNet,
// WeakMotionNet, SelfMotionNet. Module names equal the reference state_dict keys, so a reference
// checkpoint maps by dropping `module.`.
#pragma once

#include <torch/torch.h>

#include <map>
#include <memory>
#include <string>

#include "core/registry.hpp"

namespace motionlab::model {

struct ModelOptions {
  int frames = 5;            // input BEV frames (PreSegNet: 1)
  int height_channels = 13;  // height bins = conv input channels
  double width = 1.0;        // channel multiplier (1 = the reference model)
  int grid_h = 256, grid_w = 256;  // for summaries and input checks; the network itself is fully convolutional
  int future_steps = 20;     // MotionNet: future sweeps its motion head predicts (offsets per sweep)
};

int scaled(int channels, double width);  // max(1, round(channels * width))

// Equivalent, faster ways to run the same network (all off = the reference computation):
//  temporal_2d:   each (3, 1, 1) Conv3d as a 1x1 Conv2d over three stacked frames (no 5-D permutes); exact
//                 up to float summation order, in training and inference. On by default (it saves
//                 the 5-D permute copies; measured 4% faster per training step, same speed at inference).
//  channels_last: NHWC activations and weights (the BEV input already is NHWC); implies temporal_2d.
//  fold_bn:       inference only: BatchNorm folded into the preceding convolution (snapshot of the current
//                 weights and running statistics; forward in training mode refuses).
struct FastPath {
  bool temporal_2d = true;
  bool channels_last = false;
  bool fold_bn = false;
};

// Folded (weight, bias) per convolution, filled by NetworkImpl::set_fast_path.
struct FoldedConvs {
  std::map<const torch::nn::Conv2dImpl*, std::pair<torch::Tensor, torch::Tensor>> by_conv;
};

// conv + BN + ReLU with the reference's names for the temporal (3, 1, 1) convolution.
class Conv3DBlockImpl : public torch::nn::Module {
 public:
  Conv3DBlockImpl(int in, int out);
  // (B*T, C, H, W) -> (B*(T-2), C', H, W)
  torch::Tensor forward(const torch::Tensor& x, std::int64_t batch, bool as_2d = false);
  torch::nn::Conv3d conv3d{nullptr};
  torch::nn::BatchNorm3d bn3d{nullptr};
};
TORCH_MODULE(Conv3DBlock);

class STPNImpl : public torch::nn::Module {
 public:
  // temporal = false: STPN_Seg (no conv3d blocks, single frame) of PreSegNet.
  STPNImpl(int in_channels, double width, bool temporal);
  // (B*T, C, H, W), frames of a sample consecutive -> (B, 32w, H, W)
  torch::Tensor forward(const torch::Tensor& x, std::int64_t batch);
  bool temporal() const { return temporal_; }
  FastPath fast;
  const FoldedConvs* folded = nullptr;

  torch::nn::Conv2d conv_pre_1{nullptr}, conv_pre_2{nullptr};
  torch::nn::BatchNorm2d bn_pre_1{nullptr}, bn_pre_2{nullptr};
  Conv3DBlock conv3d_1{nullptr}, conv3d_2{nullptr};
  torch::nn::Conv2d conv1_1{nullptr}, conv1_2{nullptr}, conv2_1{nullptr}, conv2_2{nullptr}, conv3_1{nullptr},
      conv3_2{nullptr}, conv4_1{nullptr}, conv4_2{nullptr}, conv5_1{nullptr}, conv5_2{nullptr}, conv6_1{nullptr},
      conv6_2{nullptr}, conv7_1{nullptr}, conv7_2{nullptr}, conv8_1{nullptr}, conv8_2{nullptr};
  torch::nn::BatchNorm2d bn1_1{nullptr}, bn1_2{nullptr}, bn2_1{nullptr}, bn2_2{nullptr}, bn3_1{nullptr},
      bn3_2{nullptr}, bn4_1{nullptr}, bn4_2{nullptr}, bn5_1{nullptr}, bn5_2{nullptr}, bn6_1{nullptr},
      bn6_2{nullptr}, bn7_1{nullptr}, bn7_2{nullptr}, bn8_1{nullptr}, bn8_2{nullptr};

 private:
  bool temporal_;
};
TORCH_MODULE(STPN);

// conv1 3x3 + bn1 + ReLU, conv2 1x1 to K channels.
class HeadImpl : public torch::nn::Module {
 public:
  HeadImpl(int channels, int k);
  torch::Tensor forward(const torch::Tensor& x);
  const FoldedConvs* folded = nullptr;
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr};
};
TORCH_MODULE(Head);

struct NetOutput {
  torch::Tensor disp;  // (B, 2, H, W): dx, dy for the next 0.5 s; undefined for PreSegNet
  torch::Tensor fgbg;  // (B, 2, H, W) logits, channel 0 = BG; undefined for SelfMotionNet
  // MotionNet only: per-sweep offsets (B, 2S, H, W; sweep s at channels 2s, 2s+1), the 5-class cell logits
  // (bg, vehicle, pedestrian, bike, other) and the 2-class motion state logits (static, moving).
  torch::Tensor offsets, cell_class, state;
};

// Base of every network: input (B, T, H, W, C) occupancy, oldest frame first.
class NetworkImpl : public torch::nn::Module {
 public:
  NetworkImpl(std::string name, ModelOptions options) : name_(std::move(name)), options_(options) {}
  virtual NetOutput forward(const torch::Tensor& bev) = 0;
  const std::string& name() const { return name_; }
  const ModelOptions& options() const { return options_; }
  bool has_motion_head() const { return motion_pred.get() != nullptr; }
  bool has_fgbg_head() const { return FGBG_classify.get() != nullptr; }
  void set_fast_path(const FastPath& fast);
  const FastPath& fast_path() const { return fast_; }

  Head motion_pred{nullptr};
  Head FGBG_classify{nullptr};  // NOLINT: the reference key name
  STPN stpn{nullptr};

 protected:
  torch::Tensor to_stpn_input(const torch::Tensor& bev) const;  // checks, -> (B*T, C, H, W)
  torch::Tensor features(const torch::Tensor& bev);              // STPN output (B, 32w, H, W)

 private:
  std::string name_;
  ModelOptions options_;
  FastPath fast_;
  FoldedConvs folded_;
};
using Network = std::shared_ptr<NetworkImpl>;

// One forward pass with the convolutions (and matrix products) autocast to bfloat16 when `bf16`: the
// training option train.precision = bf16 and `model run --bf16`. Parameters, BatchNorm statistics and
// gradients stay fp32; the outputs come back as fp32. Without `bf16` it is net.forward(bev).
NetOutput forward_in_precision(NetworkImpl& net, const torch::Tensor& bev, bool bf16);

class PreSegNetImpl : public NetworkImpl {
 public:
  explicit PreSegNetImpl(ModelOptions o);
  NetOutput forward(const torch::Tensor& bev) override;
};

class WeakMotionNetImpl : public NetworkImpl {
 public:
  explicit WeakMotionNetImpl(ModelOptions o);
  NetOutput forward(const torch::Tensor& bev) override;
};

class SelfMotionNetImpl : public NetworkImpl {
 public:
  explicit SelfMotionNetImpl(ModelOptions o);
  NetOutput forward(const torch::Tensor& bev) override;
};

// MotionNet (Wu et al., CVPR 2020), the fully supervised baseline: STPN + cell class (5), motion state (2)
// and motion (2 x future_steps offsets) heads. disp is the cumulative offset at the sweep nearest 0.5 s;
// fgbg is (bg logit, the largest non-bg logit), so argmax over it is "argmax of the classes is bg".
class MotionNetImpl : public NetworkImpl {
 public:
  explicit MotionNetImpl(ModelOptions o);
  NetOutput forward(const torch::Tensor& bev) override;
  Head cell_classify{nullptr}, state_classify{nullptr};
};

// (B, 2S, H, W) per-sweep offsets -> (B, S, 2, H, W) cumulative displacements.
torch::Tensor cumulative_displacement(const torch::Tensor& offsets);

struct ModelEntry {
  std::function<Network(const ModelOptions&)> make;
  bool temporal;  // takes a sequence (false: a single frame)
};
const Registry<ModelEntry>& models();
Network make_network(const std::string& name, ModelOptions options);  // fixes frames = 1 for PreSegNet

// Trainable parameter count (BN running statistics excluded).
std::int64_t parameter_count(const torch::nn::Module& m);

}  // namespace motionlab::model
