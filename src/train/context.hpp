// What every stage of a training run shares: the resolved config, the method and the network it trains,
// the grid, the opened sample cache, and the per-run supervision state (which keyframes carry partial
// labels, omega per sample, PreSegNet's predicted FG masks).
#pragma once

#include <array>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "config/experiment.hpp"
#include "data/bev_grid.hpp"
#include "data/prepare.hpp"
#include "model/networks.hpp"

namespace motionlab::train {

class Method;

struct Context {
  config::ExperimentConfig cfg;
  nlohmann::json canonical;  // the experiment's canonical form (what its run id hashes)
  const Method* method = nullptr;
  std::string network;    // the network of the motion stage
  bool seg_head = false;  // the motion stage trains the FG/BG head (L_cls)
  data::BevGrid grid;
  loss::MotionLossOptions motion_loss;  // the resolved loss options (cfg.loss.options(), once)
  std::string hash;       // data config hash of the cache
  data::CacheIndex cache;
  int threads = 1;
  torch::Device device{torch::kCPU};    // runtime.device resolved
  std::set<std::string> annotated;      // keyframe tokens carrying partial labels (all of them in per_frame mode)
  std::map<std::string, double> omega;  // sample name -> omega (one_frame_per_sequence)
  std::map<std::string, std::array<std::vector<std::uint8_t>, 3>> predicted_fg;  // PreSegNet masks per sample
};

// runtime.device as a torch device for the process that is rank `local_rank` on its machine: auto = a GPU
// when LibTorch has one, else the CPU; auto and cuda take GPU local_rank mod the visible count (one GPU a
// rank where a node has as many as it runs ranks: `train --nproc`, torchrun, srun with a GPU a task), cuda:N
// GPU N for every rank. InputError naming the key for a malformed name or a GPU this LibTorch cannot reach.
torch::Device resolve_device(const std::string& name, int local_rank = 0);

// The GPU index of that rule, for a name already known to be cuda, cuda:N (index >= 0) or auto: `index`
// when the name has one (-1: none), else local_rank mod count.
int rank_cuda_index(int index, int local_rank, int count);

// Resolves the method and its network (InputError naming model.name or method), opens the cache.
Context make_context(const config::ResolvedExperiment& exp, const std::filesystem::path& cache_override);

// Which keyframes carry partial labels, and omega per training sample (spec section 4 and Q9).
void assign_annotations(Context& c, const std::vector<data::CacheEntry>& train);

// One forward pass in the run's precision (train.precision; outputs fp32).
model::NetOutput forward(const Context& c, model::NetworkImpl& net, const torch::Tensor& x);

model::ModelOptions model_options(const Context& c, bool single_frame);

// Seeds of the sample draws: splitmix64 of two values, FNV-1a of a name.
std::uint64_t mix(std::uint64_t a, std::uint64_t b);
std::uint64_t str_hash(const std::string& s);

}  // namespace motionlab::train
