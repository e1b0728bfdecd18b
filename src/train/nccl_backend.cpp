#include "train/nccl_backend.hpp"

#include <unistd.h>

#include <cstdio>

// Only torch headers and this file's own: CMake's trial compile of this file (CMakeLists.txt, "NCCL")
// must see what the build sees.
#ifdef MOTIONLAB_HAVE_NCCL
#include <ATen/cuda/CUDAContext.h>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

namespace motionlab::train::dist {

#ifdef MOTIONLAB_HAVE_NCCL

namespace {

c10d::ReduceOp reduce_op(ReduceKind k) {
  switch (k) {
    case ReduceKind::kMin: return c10d::ReduceOp::MIN;
    case ReduceKind::kMax: return c10d::ReduceOp::MAX;
    case ReduceKind::kSum: break;
  }
  return c10d::ReduceOp::SUM;
}

// LibTorch 2.2 and later want shutdown() before the group is destroyed (else a warning at exit); older
// ones have none.
template <typename T>
auto shutdown_if_any(T& pg, int) -> decltype(pg.shutdown(), void()) {
  pg.shutdown();
}
template <typename T>
void shutdown_if_any(T&, long) {}

class NcclGroup final : public Nccl {
 public:
  NcclGroup(const c10::intrusive_ptr<c10d::Store>& store, int rank, int world, int gpu, std::chrono::milliseconds timeout)
      : gpu_(torch::kCUDA, static_cast<c10::DeviceIndex>(gpu)) {
    auto o = c10d::ProcessGroupNCCL::Options::create();
    o->timeout = timeout;
    pg_ = c10::make_intrusive<c10d::ProcessGroupNCCL>(c10::make_intrusive<c10d::PrefixStore>("nccl", store), rank, world, o);
  }

  ~NcclGroup() override {
    try {
      shutdown_if_any(*pg_, 0);
    } catch (const std::exception&) {
      // a peer already gone: nothing left to flush
    }
  }

  void allreduce(torch::Tensor& t, ReduceKind k) override {
    c10d::AllreduceOptions o;
    o.reduceOp = reduce_op(k);
    on_gpu(t, [&](std::vector<at::Tensor>& v) { return pg_->allreduce(v, o); });
  }

  void broadcast(torch::Tensor& t, int root) override {
    c10d::BroadcastOptions o;
    o.rootRank = root;
    on_gpu(t, [&](std::vector<at::Tensor>& v) { return pg_->broadcast(v, o); });
  }

 private:
  template <typename F>
  void on_gpu(torch::Tensor& t, F&& f) {
    if (t.is_cuda()) {
      std::vector<at::Tensor> v{t};
      f(v)->wait();
      return;
    }
    std::vector<at::Tensor> v{t.to(gpu_)};
    f(v)->wait();
    t.copy_(v[0].to(torch::kCPU));
  }

  torch::Device gpu_;
  c10::intrusive_ptr<c10d::ProcessGroupNCCL> pg_;
};

}  // namespace

bool nccl_built() { return true; }

std::string gpu_place(int gpu) {
  char host[256] = {0};
  if (::gethostname(host, sizeof host - 1) != 0) host[0] = 0;
  const cudaDeviceProp* p = at::cuda::getDeviceProperties(static_cast<c10::DeviceIndex>(gpu));
  char pci[64];
  std::snprintf(pci, sizeof pci, "%04x:%02x:%02x", unsigned(p->pciDomainID), unsigned(p->pciBusID), unsigned(p->pciDeviceID));
  return std::string(host) + " " + pci;
}

std::unique_ptr<Nccl> make_nccl(const c10::intrusive_ptr<c10d::Store>& store, int rank, int world, int gpu,
                                std::chrono::milliseconds timeout) {
  return std::make_unique<NcclGroup>(store, rank, world, gpu, timeout);
}

#else

bool nccl_built() { return false; }

std::string gpu_place(int) { return ""; }

std::unique_ptr<Nccl> make_nccl(const c10::intrusive_ptr<c10d::Store>&, int, int, int, std::chrono::milliseconds) {
  return nullptr;
}

#endif

}  // namespace motionlab::train::dist
