// Data-parallel training over c10d process groups (Gloo on CPUs, NCCL for GPU tensors where built): who the ranks are (from the launcher's
// or torchrun's RANK / WORLD_SIZE / MASTER_ADDR / MASTER_PORT, or srun's SLURM_PROCID / SLURM_STEP_NUM_TASKS),
// the group's collectives with errors a user can read (a rank that died, a master that never answered),
// and the pieces a training step uses: parameters broadcast from rank 0, gradients summed in buckets,
// BatchNorm statistics synchronised, a parameter fingerprint that proves the ranks agree.
#pragma once

#include <torch/torch.h>

#include <chrono>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/error.hpp"

namespace motionlab::train::dist {

// A collective failed because another rank stopped (killed, crashed, its node gone): that rank's own
// error (or the launcher's line) says why.
class PeerLost : public RuntimeFailure {
 public:
  using RuntimeFailure::RuntimeFailure;
};

struct Env {
  int rank = 0, world = 1, local_rank = 0;
  std::string master_addr;
  int master_port = 0;
  std::string source;  // "RANK/WORLD_SIZE" | "SLURM" | "" (one process)
};

// The process's place in a data-parallel job, from its environment: RANK and WORLD_SIZE (with MASTER_ADDR,
// MASTER_PORT, optional LOCAL_RANK) first; else an srun step of several tasks (SLURM_PROCID,
// SLURM_STEP_NUM_TASKS, SLURM_LOCALID; MASTER_ADDR or else SLURM_LAUNCH_NODE_IPADDR, MASTER_PORT or else
// 29500 + SLURM_JOB_ID % 20000). One process otherwise. InputError naming the variable when one is malformed.
Env env_from(const std::map<std::string, std::string>& vars);
Env env_from_environment();

// Whether this build has a process group backend (Gloo, or NCCL in a CUDA build): without one, connect()
// says so.
bool available();
bool gloo_built();  // Gloo (host tensors; libgloo-dev's headers at configure time)

// Which backend reduces what: auto = NCCL for CUDA tensors where the build has NCCL and every rank has a GPU
// of its own, Gloo for the rest (and for every tensor otherwise, device tensors through host copies).
enum class Backend { kAuto, kGloo, kNccl };

// InputError naming --dist-backend when this build or machine cannot give `want`.
void check_backend(Backend want);

class Group {
 public:
  // Joins (rank 0: hosts) the rendezvous at env.master_addr:master_port and builds the groups of `want`;
  // `timeout` bounds the rendezvous and every collective (NCCL's: its watchdog ends the process).
  // RuntimeFailure naming the address on a timeout; InputError for a backend this build or machine lacks.
  // `gpu`: the GPU this rank trains on (-1: the CPU). Under auto the ranks take NCCL only if every one of
  // them trains on a GPU of its own (NCCL cannot put two ranks on one GPU): they compare where their GPUs
  // are through the rendezvous, and all decide alike.
  static std::unique_ptr<Group> connect(const Env& env, std::chrono::milliseconds timeout, Backend want = Backend::kAuto,
                                        int gpu = -1);
  ~Group();

  int rank() const { return rank_; }
  int world() const { return world_; }
  int local_rank() const { return local_rank_; }  // the rank's place on its machine (its GPU)
  std::string who() const;  // "rank 1 of 2"
  std::string backend() const;  // "gloo", "nccl", "nccl (GPU tensors) and gloo (host tensors)"

  // In place, every rank with the same shapes in the same order.
  void sum(std::vector<torch::Tensor>& tensors);
  void max(std::vector<torch::Tensor>& tensors);
  void min(std::vector<torch::Tensor>& tensors);
  void broadcast(std::vector<torch::Tensor>& tensors, int root = 0);
  void barrier();
  // Whether every rank's `mine` is non-empty and no two ranks' are equal (each rank posts its own to the
  // rendezvous store and reads all the others'; the same answer on every rank).
  bool distinct_across(const std::string& mine);

  struct Impl;

 private:
  Group() = default;
  std::unique_ptr<Impl> impl_;
  int rank_ = 0, world_ = 1, local_rank_ = 0;
};

// The group of this process's training (null: one process). Set by the train command.
Group* current();
void set_current(Group* g);

// The smallest and largest value of each entry of `values` over the ranks (equal: every rank agrees).
// Values must be exact in float64 (integers below 2^53).
std::pair<std::vector<double>, std::vector<double>> range_across(Group& g, const std::vector<double>& values);

// The BatchNorm statistics sum of model::SyncBatchNormScope over `g`.
std::function<void(torch::Tensor&)> sum_across(Group& g);

// Parameters and buffers of `module` made equal to rank 0's.
void broadcast_module(Group& g, torch::nn::Module& module);

// Sums every parameter's gradient across the ranks (a missing gradient counts as zeros), in buckets of
// about `bucket_bytes`; each rank scaled its loss by its share of the batch, so the sum is the gradient
// of the whole batch's loss.
void sum_gradients(Group& g, const std::vector<torch::Tensor>& params, std::size_t bucket_bytes = 25u << 20);

// FNV-1a over the bytes of every parameter and buffer: equal on every rank, or RuntimeFailure naming
// `when` (the ranks diverged: a bug, not a user error).
void check_in_sync(Group& g, torch::nn::Module& module, const std::string& when);

// A TCP port on 127.0.0.1 free at the time of the call (the launcher's MASTER_PORT).
int free_local_port();

// The contiguous share [begin, end) of n items that rank r of `world` takes (sizes differ by at most one).
std::pair<std::size_t, std::size_t> shard(std::size_t n, int rank, int world);

}  // namespace motionlab::train::dist
