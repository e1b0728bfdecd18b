// A training method as a component: which points supervise its motion and static terms, how a batch is
// built, its loss, the stages it runs before the motion network (PreSegNet), and what its network's outputs
// mean to the evaluation. One file per method in src/train/methods/, registered by name in
// src/train/methods/registry.cpp; its name, description and config traits are in config/methods.cpp.
#pragma once

#include <torch/types.h>

#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "data/prepare.hpp"
#include "loss/motion_loss.hpp"
#include "loss/seg_loss.hpp"
#include "model/networks.hpp"
#include "config/methods.hpp"
#include "train/context.hpp"
#include "train/sample.hpp"

namespace motionlab::train {

using Terms = std::map<std::string, double>;

struct Batch {
  torch::Tensor bev;  // (B, T, H, W, C)
  std::vector<loss::MotionLossSample> motion;
  std::vector<loss::SegLossSample> seg;
  // Dense GT (full supervision): (B, S, H, W, 2), (B, S, H, W), (B, H, W, 5), (B, H, W).
  torch::Tensor gt_disp, gt_valid, gt_category, non_empty;
  double load_s = 0;
};

// Where a run's stages write (checkpoints, train.jsonl, status.json) and what they report.
struct RunFolder {
  std::filesystem::path dir;
  bool progress = true;
  nlohmann::json* summary = nullptr;  // per stage: epochs, items, throughput, phase times
};

// What the evaluation protocol sees of one sample's network output: the 0.5 s displacement (2, H, W) and
// the FG/BG logits (2, H, W; undefined without a head), contiguous fp32.
struct EvalOutput {
  torch::Tensor disp, fgbg;
};

class Method {
 public:
  virtual ~Method() = default;
  // The network the motion stage trains under `cfg` (model.name); InputError naming model.name otherwise.
  virtual std::string network(const config::ExperimentConfig& cfg) const;
  // Whether the motion stage trains the FG/BG head (L_cls) of `network`.
  virtual bool trains_seg_head(const config::ExperimentConfig& cfg, const std::string& network) const {
    return network == "weakmotionnet";
  }
  // Stages before the motion network (PreSegNet); false when one diverged.
  virtual bool before_motion(Context& c, const RunFolder& run) const { return true; }

  // The points of keyframe k (data::FrameSlot) whose Chamfer fit supervises the motion (1 = used).
  virtual std::vector<std::uint8_t> motion_points(const Context& c, const Sample& s, int k) const = 0;
  // The points of the current keyframe the static term holds still; nullopt = no static term.
  virtual std::optional<std::vector<std::uint8_t>> static_points(const Context& c, const Sample& s) const = 0;
  // The weight of the motion loss in the total (beta2 of the paper; 1 where the motion loss is all).
  virtual double motion_weight(const Context& c) const { return c.cfg.train.beta2; }

  // One training batch of the motion stage; the default is the weak supervision of the paper's methods.
  virtual Batch make_batch(const Context& c, const std::vector<data::CacheEntry>& entries, int epoch) const;
  // The loss of a batch (scalar; undefined = skip the batch, no optimizer step); `terms` gets its parts.
  virtual torch::Tensor loss(const Context& c, const model::NetOutput& out, const Batch& b, int epoch, Terms& terms) const;
  // Sample n of a batch's output as the protocol sees it.
  virtual EvalOutput eval_output(const Context& c, const model::NetOutput& out, std::int64_t n) const;
};

// The methods by name (the names of config::method_catalog()).
const Method& method(const std::string& name);
std::vector<std::string> method_names();
// Adds a method from outside the tree (a program that links motionlab_lib), before any training starts:
// its catalogue entry (what `method:` is checked against, `motionlab list method`) and its implementation,
// under one name. logic_error for a name in use.
void register_method(const std::string& name, const std::string& description, const config::MethodTraits& traits,
                     std::shared_ptr<const Method> implementation);

// Checks, before any work, what needs the torch side: the penalty's implementation, a network the method
// can train, the device; InputError naming the key otherwise. train_run calls it first.
void check_experiment(const config::ResolvedExperiment& exp);

}  // namespace motionlab::train
