// NCCL for the CUDA tensors of a data-parallel training, where this LibTorch has it: a CUDA build of
// LibTorch and nccl.h at configure time. CMake compiles nccl_backend.cpp with MOTIONLAB_HAVE_NCCL only
// after a trial compile of this very file succeeded; otherwise the functions below say there is none,
// and the ranks reduce through Gloo (host copies of device tensors).
#pragma once

#include <torch/csrc/distributed/c10d/Store.hpp>
#include <torch/torch.h>

#include <chrono>
#include <memory>
#include <string>

namespace motionlab::train::dist {

enum class ReduceKind { kSum, kMin, kMax };

class Nccl {
 public:
  virtual ~Nccl() = default;
  // In place, every rank in the same order. A CUDA tensor is reduced on its GPU: queued on NCCL's stream,
  // the current stream waits for it, the host does not. A host tensor goes through a copy on the group's
  // GPU (and the host waits for the result).
  virtual void allreduce(torch::Tensor& t, ReduceKind op) = 0;
  virtual void broadcast(torch::Tensor& t, int root) = 0;
};

// Whether this build has NCCL.
bool nccl_built();

// Where a visible GPU is: "<host> <PCI domain:bus:device>" (the same GPU seen by two processes, whatever
// CUDA_VISIBLE_DEVICES numbers it), in a build with NCCL; "" otherwise.
std::string gpu_place(int gpu);

// A group of `world` ranks over `store` (its keys under the prefix "nccl"); the communicator is made at
// the first collective. `gpu`: the GPU of this rank (host tensors are reduced there); `timeout`: NCCL's
// watchdog ends a process whose collective takes longer. Null where the build has no NCCL.
std::unique_ptr<Nccl> make_nccl(const c10::intrusive_ptr<c10d::Store>& store, int rank, int world, int gpu,
                                std::chrono::milliseconds timeout);

}  // namespace motionlab::train::dist
