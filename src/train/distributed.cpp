#include "train/distributed.hpp"

#include <dlfcn.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <cstdlib>
#include <numeric>
#include <set>

#include "core/error.hpp"

#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#include <torch/cuda.h>

#include "train/capabilities.hpp"
#include "core/provenance.hpp"
#include "train/context.hpp"
#include "train/nccl_backend.hpp"

#ifdef MOTIONLAB_HAVE_GLOO
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#endif

extern char** environ;

namespace motionlab::train::dist {

namespace {

Group* g_current = nullptr;

int int_var(const std::map<std::string, std::string>& v, const std::string& name, int lo, int hi) {
  const auto it = v.find(name);
  if (it == v.end()) throw InputError("environment: " + name + " is not set (needed for data-parallel training)");
  try {
    std::size_t used = 0;
    const long x = std::stol(it->second, &used);
    if (used != it->second.size() || x < lo || x > hi) throw std::out_of_range("range");
    return int(x);
  } catch (const std::exception&) {
    throw InputError("environment: " + name + "=" + it->second + " is not an integer in [" + std::to_string(lo) + ", " +
                     std::to_string(hi) + "]");
  }
}

std::string str_var(const std::map<std::string, std::string>& v, const std::string& name, const std::string& fallback) {
  const auto it = v.find(name);
  return it == v.end() || it->second.empty() ? fallback : it->second;
}

// LibTorch 1.13 logs through glog: a rendezvous timeout would print glog's own lines before ours. Errors
// are reported by motionlab (one line); glog keeps FATAL only. No-op where LibTorch has no glog (2.x).
void quiet_glog() {
  if (auto* level = static_cast<int*>(::dlsym(RTLD_DEFAULT, "_ZN3fLI17FLAGS_minloglevelE"))) *level = 3;
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

Env env_from(const std::map<std::string, std::string>& v) {
  Env e;
  if (v.count("RANK") || v.count("WORLD_SIZE")) {
    e.world = int_var(v, "WORLD_SIZE", 1, 65536);
    e.rank = int_var(v, "RANK", 0, e.world - 1);
    e.local_rank = v.count("LOCAL_RANK") ? int_var(v, "LOCAL_RANK", 0, 65535) : e.rank;
    e.source = "RANK/WORLD_SIZE";
    if (e.world > 1) {
      e.master_addr = str_var(v, "MASTER_ADDR", "");
      if (e.master_addr.empty()) throw InputError("environment: MASTER_ADDR is not set (the host of rank 0)");
      e.master_port = int_var(v, "MASTER_PORT", 1, 65535);
    }
    return e;
  }
  // An srun step of several tasks (the batch script itself, one task, is not a rank).
  if (v.count("SLURM_STEP_NUM_TASKS") && v.count("SLURM_PROCID")) {
    const int tasks = int_var(v, "SLURM_STEP_NUM_TASKS", 1, 65536);
    if (tasks > 1) {
      e.world = tasks;
      e.rank = int_var(v, "SLURM_PROCID", 0, tasks - 1);
      e.local_rank = v.count("SLURM_LOCALID") ? int_var(v, "SLURM_LOCALID", 0, 65535) : 0;
      e.source = "SLURM";
      e.master_addr = str_var(v, "MASTER_ADDR", str_var(v, "SLURM_LAUNCH_NODE_IPADDR", ""));
      if (e.master_addr.empty())
        throw InputError("environment: neither MASTER_ADDR nor SLURM_LAUNCH_NODE_IPADDR is set (the host of rank 0)");
      if (v.count("MASTER_PORT")) {
        e.master_port = int_var(v, "MASTER_PORT", 1, 65535);
      } else {
        const int job = v.count("SLURM_JOB_ID") ? int_var(v, "SLURM_JOB_ID", 0, 2147483647) : 0;
        e.master_port = 29500 + job % 20000;
      }
    }
  }
  return e;
}

Env env_from_environment() {
  std::map<std::string, std::string> v;
  for (char** p = environ; p && *p; ++p) {
    const std::string kv = *p;
    const auto eq = kv.find('=');
    if (eq != std::string::npos) v[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  return env_from(v);
}

int free_local_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) throw RuntimeFailure(std::string("no socket for a free port (") + std::strerror(errno) + ")");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd);
    throw RuntimeFailure("cannot find a free port on 127.0.0.1 (" + why + ")");
  }
  ::close(fd);
  return ntohs(a.sin_port);
}

Group* current() { return g_current; }
void set_current(Group* g) { g_current = g; }

std::string Group::who() const { return "rank " + std::to_string(rank_) + " of " + std::to_string(world_); }

std::pair<std::size_t, std::size_t> shard(std::size_t n, int rank, int world) {
  const std::size_t w = std::size_t(std::max(1, world)), r = std::size_t(rank);
  const std::size_t base = n / w, extra = n % w;
  const std::size_t begin = r * base + std::min(r, extra);
  return {begin, begin + base + (r < extra ? 1 : 0)};
}

#ifdef MOTIONLAB_HAVE_GLOO
constexpr bool kGloo = true;
#else
constexpr bool kGloo = false;
#endif

bool available() { return kGloo || nccl_built(); }
bool gloo_built() { return kGloo; }

struct Group::Impl {
  c10::intrusive_ptr<c10d::Store> store;
#ifdef MOTIONLAB_HAVE_GLOO
  c10::intrusive_ptr<c10d::ProcessGroupGloo> gloo;  // host tensors (and device tensors through host copies)
#endif
  std::unique_ptr<Nccl> nccl;                      // CUDA tensors, where chosen
  std::chrono::milliseconds timeout{0};
  int distinct_calls = 0;
};

namespace {

// A collective that failed: another rank stopped (killed, crashed, its node gone) or hung past the timeout.
[[noreturn]] void collective_failed(const Group& g, const char* what, const char* by, const std::exception& e,
                                    std::chrono::milliseconds t) {
  const std::string m = first_line(e.what());
  const bool timed_out = m.find("imed out") != std::string::npos || m.find("imeout") != std::string::npos;
  if (timed_out)
    throw RuntimeFailure(g.who() + ": " + what + " failed: no answer from the other ranks within " +
                         std::to_string(t.count() / 1000) + " s (" + by + ": " + m + ")");
  throw PeerLost(g.who() + ": " + what + " failed: another rank stopped (" + by + ": " + m + "); its own error says why");
}

// One collective on every tensor of `t`: NCCL for CUDA tensors where the group has it, else Gloo (device
// tensors through host copies), else NCCL for host tensors too (through a copy on the rank's GPU).
void run(const Group& g, const Group::Impl& impl, const char* what, std::vector<torch::Tensor>& t, ReduceKind op,
         int root) {
  bool host = true;
  for (const auto& x : t) host = host && x.is_cpu();
  const bool nccl = impl.nccl && (!host || !kGloo);
  try {
    if (nccl) {
      for (auto& x : t) root < 0 ? impl.nccl->allreduce(x, op) : impl.nccl->broadcast(x, root);
      return;
    }
#ifdef MOTIONLAB_HAVE_GLOO
    std::vector<torch::Tensor> h;
    if (!host)
      for (const auto& x : t) h.push_back(x.to(torch::kCPU));
    std::vector<torch::Tensor>& use = host ? t : h;
    c10::intrusive_ptr<c10d::Work> work;
    if (root >= 0) {
      c10d::BroadcastOptions o;
      o.rootRank = root;
      work = impl.gloo->broadcast(use, o);
    } else {
      c10d::AllreduceOptions o;
      o.reduceOp = op == ReduceKind::kMin ? c10d::ReduceOp::MIN : op == ReduceKind::kMax ? c10d::ReduceOp::MAX : c10d::ReduceOp::SUM;
      work = impl.gloo->allreduce(use, o);
    }
    work->wait(impl.timeout);
    if (!host)
      for (std::size_t i = 0; i < t.size(); ++i) t[i].copy_(h[i]);
#endif
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    collective_failed(g, what, nccl ? "nccl" : "gloo", e, impl.timeout);
  }
}

}  // namespace

std::string Group::backend() const {
  if (impl_ && impl_->nccl) return kGloo ? "nccl (GPU tensors) and gloo (host tensors)" : "nccl";
  return "gloo";
}

void check_backend(Backend want) {
  if (want == Backend::kNccl && !nccl_built())
    throw InputError("--dist-backend nccl: this motionlab was built without NCCL (it needs a LibTorch with CUDA and "
                     "nccl.h when CMake configures; see docs/gpu.md)");
  if (want == Backend::kNccl && !torch::cuda::is_available()) throw InputError("--dist-backend nccl: this machine shows no CUDA device");
  if (want == Backend::kGloo && !kGloo)
    throw InputError("--dist-backend gloo: this motionlab was built without Gloo (install libgloo-dev and rebuild)");
}

bool Group::distinct_across(const std::string& mine) {
  const std::string key = "motionlab/distinct/" + std::to_string(impl_->distinct_calls++) + "/";
  impl_->store->set(key + std::to_string(rank_), std::vector<std::uint8_t>(mine.begin(), mine.end()));
  std::set<std::string> seen;
  bool all = true;
  for (int r = 0; r < world_; ++r) {
    std::vector<std::uint8_t> v;
    try {
      v = impl_->store->get(key + std::to_string(r));
    } catch (const std::exception& e) {
      collective_failed(*this, "comparing across the ranks", "store", e, impl_->timeout);
    }
    const std::string s(v.begin(), v.end());
    all = all && !s.empty();
    seen.insert(s);
  }
  return all && int(seen.size()) == world_;
}

std::unique_ptr<Group> Group::connect(const Env& env, std::chrono::milliseconds timeout, Backend want, int gpu) {
  const std::string who = "rank " + std::to_string(env.rank) + " of " + std::to_string(env.world);
  check_backend(want);
  if (!kGloo && !nccl_built())
    throw RuntimeFailure(who + ": this motionlab was built without Gloo (install libgloo-dev and rebuild) and cannot "
                         "train data-parallel");
  quiet_glog();
  std::unique_ptr<Group> g(new Group());
  g->rank_ = env.rank, g->world_ = env.world, g->local_rank_ = env.local_rank;
  g->impl_ = std::make_unique<Impl>();
  g->impl_->timeout = timeout;
  const std::string where = env.master_addr + ":" + std::to_string(env.master_port);
  const std::string secs = std::to_string(timeout.count() / 1000) + " s";
  try {
    c10d::TCPStoreOptions so;
    so.port = std::uint16_t(env.master_port);
    so.isServer = env.rank == 0;
    so.numWorkers = std::size_t(env.world);
    so.waitWorkers = true;
    so.timeout = timeout;
    g->impl_->store = c10::make_intrusive<c10d::TCPStore>(env.master_addr, so);
  } catch (const std::exception& e) {
    const std::string m = first_line(e.what());
    if (env.rank == 0 && (m.find("in use") != std::string::npos || m.find("bind") != std::string::npos))
      throw RuntimeFailure(g->who() + ": cannot host the rendezvous at " + where + " (" + m + "); choose another MASTER_PORT");
    if (env.rank == 0)
      throw RuntimeFailure(g->who() + ": the other ranks did not join the rendezvous at " + where + " within " + secs +
                           " (" + m + ")");
    throw RuntimeFailure(g->who() + ": no rendezvous at " + where + " within " + secs +
                         ": is rank 0 running there? (MASTER_ADDR / MASTER_PORT; " + m + ")");
  }
#ifdef MOTIONLAB_HAVE_GLOO
  try {
    auto o = c10d::ProcessGroupGloo::Options::create();
    o->timeout = timeout;
    // The interface that reaches the master (loopback for one machine).
    o->devices.push_back(env.master_addr == "127.0.0.1" || env.master_addr == "localhost"
                             ? c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1")
                             : c10d::ProcessGroupGloo::createDefaultDevice());
    g->impl_->gloo = c10::make_intrusive<c10d::ProcessGroupGloo>(g->impl_->store, env.rank, env.world, o);
  } catch (const std::exception& e) {
    throw RuntimeFailure(g->who() + ": could not connect to the other ranks within " + secs + " (gloo: " +
                         first_line(e.what()) + ")");
  }
#endif
  if (want == Backend::kNccl || (want == Backend::kAuto && nccl_built())) {
    try {
      // Every rank on a GPU of its own: each posts where its GPU is ("" for none) and reads the others'.
      const bool own = want == Backend::kNccl || g->distinct_across(gpu >= 0 ? gpu_place(gpu) : std::string());
      if (!own && !kGloo)
        throw RuntimeFailure(g->who() + ": the ranks share a GPU or train on CPUs, NCCL needs a GPU a rank, and this "
                             "motionlab has no Gloo");
      if (own) {
        const int on = gpu >= 0 ? gpu : rank_cuda_index(-1, env.local_rank, int(torch::cuda::device_count()));
        g->impl_->nccl = make_nccl(g->impl_->store, env.rank, env.world, on, timeout);
      }
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {
      throw RuntimeFailure(g->who() + ": could not set up NCCL (" + first_line(e.what()) + ")");
    }
  }
  return g;
}

Group::~Group() = default;

void Group::sum(std::vector<torch::Tensor>& t) { run(*this, *impl_, "summing across the ranks", t, ReduceKind::kSum, -1); }
void Group::max(std::vector<torch::Tensor>& t) { run(*this, *impl_, "comparing across the ranks", t, ReduceKind::kMax, -1); }
void Group::min(std::vector<torch::Tensor>& t) { run(*this, *impl_, "comparing across the ranks", t, ReduceKind::kMin, -1); }
void Group::broadcast(std::vector<torch::Tensor>& t, int root) {
  run(*this, *impl_, "broadcasting from rank 0", t, ReduceKind::kSum, root);
}

void Group::barrier() {
  std::vector<torch::Tensor> t{torch::zeros({1})};
  sum(t);
}


std::pair<std::vector<double>, std::vector<double>> range_across(Group& g, const std::vector<double>& values) {
  std::vector<torch::Tensor> lo{torch::tensor(values, torch::kFloat64)}, hi{lo[0].clone()};
  g.min(lo);
  g.max(hi);
  auto out = [](const torch::Tensor& t) { return std::vector<double>(t.data_ptr<double>(), t.data_ptr<double>() + t.numel()); };
  return {out(lo[0]), out(hi[0])};
}

std::function<void(torch::Tensor&)> sum_across(Group& g) {
  return [&g](torch::Tensor& t) {
    std::vector<torch::Tensor> v{t};
    g.sum(v);
  };
}

void broadcast_module(Group& g, torch::nn::Module& module) {
  torch::NoGradGuard ng;
  std::vector<torch::Tensor> all;
  for (const auto& p : module.parameters()) all.push_back(p);
  for (const auto& b : module.buffers()) all.push_back(b);
  // One flat float tensor (and the integer counters as float64: exact below 2^53).
  std::vector<torch::Tensor> flat;
  for (const auto& t : all) flat.push_back(t.detach().reshape({-1}).to(torch::kFloat64));
  std::vector<torch::Tensor> one{torch::cat(flat)};
  g.broadcast(one);
  std::int64_t at = 0;
  for (auto& t : all) {
    const std::int64_t n = t.numel();
    t.copy_(one[0].narrow(0, at, n).view(t.sizes()).to(t.scalar_type()));
    at += n;
  }
}

void sum_gradients(Group& g, const std::vector<torch::Tensor>& params, std::size_t bucket_bytes) {
  torch::NoGradGuard ng;
  std::size_t i = 0;
  while (i < params.size()) {
    std::vector<torch::Tensor> grads;
    std::vector<torch::Tensor> flat;
    std::size_t bytes = 0, j = i;
    for (; j < params.size() && (j == i || bytes < bucket_bytes); ++j) {
      auto p = params[j];
      if (!p.mutable_grad().defined()) p.mutable_grad() = torch::zeros_like(p);
      grads.push_back(p.mutable_grad());
      flat.push_back(p.mutable_grad().reshape({-1}));
      bytes += std::size_t(p.numel()) * p.element_size();
    }
    std::vector<torch::Tensor> bucket{torch::cat(flat)};
    g.sum(bucket);
    std::int64_t at = 0;
    for (auto& gr : grads) {
      gr.copy_(bucket[0].narrow(0, at, gr.numel()).view(gr.sizes()));
      at += gr.numel();
    }
    i = j;
  }
}

void check_in_sync(Group& g, torch::nn::Module& module, const std::string& when) {
  std::uint64_t h = 1469598103934665603ull;
  auto add = [&h](const torch::Tensor& t) {
    const torch::Tensor c = t.detach().to(torch::kCPU).contiguous();
    const auto* p = static_cast<const unsigned char*>(c.data_ptr());
    for (std::size_t k = 0, n = std::size_t(c.numel()) * c.element_size(); k < n; ++k) h = (h ^ p[k]) * 1099511628211ull;
  };
  for (const auto& p : module.parameters()) add(p);
  for (const auto& b : module.buffers()) add(b);
  // As two 32-bit halves (exact in float64).
  const auto [lo, hi] = range_across(g, {double(h >> 32), double(h & 0xffffffffu)});
  if (lo != hi)
    throw RuntimeFailure(g.who() + ": the ranks' parameters differ " + when + " (a data-parallel bug; please report it)");
}

}  // namespace motionlab::train::dist

namespace motionlab::train {

std::string capabilities_line() {
  return capabilities_text(torch::cuda::is_available() ? int(torch::cuda::device_count()) : 0, dist::gloo_built(),
                           dist::nccl_built());
}

}  // namespace motionlab::train
