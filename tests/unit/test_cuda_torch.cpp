// The GPU path: the loss and its gradient on a GPU against the CPU's, a network's forward and backward on a
// GPU against the CPU's, bf16 autocast there, an NCCL group's collectives (skipped, saying so, without a CUDA device: they run in
// scripts/device-check.sh); and runtime.device's resolution and errors, which run everywhere.
#include <gtest/gtest.h>
#include <cstdio>
#include <torch/torch.h>

#include "core/error.hpp"
#include "core/torch_compat.hpp"
#include "loss/motion_loss.hpp"
#include "model/networks.hpp"
#include "support/testing.hpp"
#include "train/context.hpp"
#include "train/distributed.hpp"
#include "train/nccl_backend.hpp"

using namespace motionlab;

namespace {

#define REQUIRE_CUDA() \
  if (!torch::cuda::is_available()) GTEST_SKIP() << "no CUDA device here (scripts/device-check.sh runs this on a GPU)"

// Points on boxes that move between frames (as bench_loss), n per frame.
torch::Tensor frame(int n, double shift, std::uint64_t seed) {
  torch::manual_seed(seed);
  const torch::Tensor centres = torch::rand({40, 3}) * 50 - 25;
  torch::Tensor vel = torch::randn({40, 3}) * 0.5;
  vel.select(1, 2).zero_();
  torch::manual_seed(seed + 7 + std::uint64_t(shift * 10 + 10));
  const torch::Tensor which = torch::randint(0, 40, {n}, torch::kInt64);
  return centres.index_select(0, which) + shift * vel.index_select(0, which) + (torch::rand({n, 3}) - 0.5) * 2;
}

}  // namespace

TEST(Device, AutoIsTheCpuWithoutAGpuAndBadNamesAreRefused) {
  if (!torch::cuda::is_available()) {
    EXPECT_TRUE(train::resolve_device("auto").is_cpu());
    EXPECT_NE(test::input_error_of([] { train::resolve_device("cuda"); }).find("runtime.device: cuda, but this LibTorch"),
              std::string::npos);
    EXPECT_NE(test::input_error_of([] { train::resolve_device("cuda:1"); }).find("sees no CUDA device"), std::string::npos);
  } else {
    EXPECT_TRUE(train::resolve_device("auto").is_cuda());
    EXPECT_NE(test::input_error_of([] { train::resolve_device("cuda:99"); }).find("CUDA device"), std::string::npos);
  }
  EXPECT_TRUE(train::resolve_device("cpu").is_cpu());
  for (const char* bad : {"gpu", "cuda:", "cuda:-1", "cuda:0x", "CPU"})
    EXPECT_NE(test::input_error_of([&] { train::resolve_device(bad); }).find("is not auto, cpu, cuda or cuda:N"),
              std::string::npos)
        << bad;
}

// Data-parallel ranks on a GPU node: cuda and auto give local rank r GPU r (mod the GPUs it sees: srun with
// one GPU a task shows each task its own as GPU 0, and ranks beyond the count share); cuda:N pins all.
TEST(Device, EachLocalRankTakesItsOwnGpuUnlessTheConfigNamesOne) {
  EXPECT_EQ(train::rank_cuda_index(-1, 0, 8), 0);
  EXPECT_EQ(train::rank_cuda_index(-1, 3, 8), 3);
  EXPECT_EQ(train::rank_cuda_index(-1, 7, 8), 7);
  EXPECT_EQ(train::rank_cuda_index(-1, 5, 1), 0);   // srun --gpus-per-task=1: every task sees its GPU as 0
  EXPECT_EQ(train::rank_cuda_index(-1, 5, 4), 1);   // 8 ranks on 4 GPUs: two a GPU
  EXPECT_EQ(train::rank_cuda_index(2, 0, 4), 2);    // cuda:2 for every rank
  EXPECT_EQ(train::rank_cuda_index(2, 3, 4), 2);
  if (torch::cuda::is_available()) {
    const int n = int(torch::cuda::device_count());
    EXPECT_EQ(train::resolve_device("cuda", 1).index(), 1 % n);
    EXPECT_EQ(train::resolve_device("auto", n).index(), 0);
    EXPECT_EQ(train::resolve_device("cuda:0", 1).index(), 0);
  } else {
    EXPECT_TRUE(train::resolve_device("auto", 3).is_cpu());
  }
}

// 12k points per frame, RCCD + smoothness and the Chamfer-L2 baseline, two samples: value and gradient
// of the GPU loss (dense neighbours on the GPU) against the CPU loss (KD-tree). Tolerance: float32 sums
// in another order on the GPU (relative 1e-5 on the value; 1e-4 relative + 1e-7 absolute on the per-cell
// gradient, whose entries sum a few hundred point terms each).
TEST(CudaLoss, TheLossAndItsGradientOnTheGpuAreTheCpus) {
  REQUIRE_CUDA();
  std::vector<loss::MotionLossSample> batch(2);
  for (std::size_t b = 0; b < 2; ++b) {
    batch[b].past = frame(12000, -1, 10 + b);
    batch[b].current = frame(12000, 0, 10 + b);
    batch[b].future = frame(12000, 1, 10 + b);
  }
  const data::BevGrid grid;
  torch::manual_seed(3);
  const torch::Tensor host = 0.2 * torch::randn({2, 2, 256, 256});
  for (const char* preset : {"rccd_smooth", "chamfer_l2"}) {
    const auto o = loss::loss_presets().get(preset).options;
    torch::Tensor dc = host.clone().requires_grad_(true), dg = host.to(torch::kCUDA).requires_grad_(true);
    auto rc = loss::motion_loss(dc, batch, o, grid, 20, 2);
    auto rg = loss::motion_loss(dg, batch, o, grid, 20, 2);
    rc.total.backward();
    rg.total.backward();
    const double vc = rc.total.item<double>(), vg = rg.total.item<double>();
    EXPECT_NEAR(vg, vc, 1e-5 * std::abs(vc)) << preset;
    const torch::Tensor gg = dg.grad().to(torch::kCPU);
    EXPECT_TRUE(torch::allclose(gg, dc.grad(), 1e-4, 1e-7)) << preset << ": max diff " << (gg - dc.grad()).abs().max().item<double>();
  }
}

// A quarter-width WeakMotionNet (batch 2, 64 x 64): outputs and parameter gradients on the GPU against the
// CPU, TF32 off (cuDNN's float32 convolutions then differ from oneDNN's by summation order only).
TEST(CudaModel, ForwardAndBackwardOnTheGpuAreTheCpus) {
  REQUIRE_CUDA();
  at::globalContext().setAllowTF32CuDNN(false);
  at::globalContext().setAllowTF32CuBLAS(false);
  model::ModelOptions mo;
  mo.width = 0.25;
  mo.grid_h = mo.grid_w = 64;
  torch::manual_seed(0);
  auto cpu = model::make_network("weakmotionnet", mo);
  torch::manual_seed(0);
  auto gpu = model::make_network("weakmotionnet", mo);
  gpu->to(torch::kCUDA);
  cpu->train();
  gpu->train();
  torch::manual_seed(1);
  const torch::Tensor x = (torch::rand({2, 5, 64, 64, 13}) < 0.1).to(torch::kFloat32);
  const auto oc = cpu->forward(x);
  const auto og = gpu->forward(x.to(torch::kCUDA));
  EXPECT_TRUE(torch::allclose(og.disp.to(torch::kCPU), oc.disp, 1e-3, 1e-4));
  EXPECT_TRUE(torch::allclose(og.fgbg.to(torch::kCPU), oc.fgbg, 1e-3, 1e-4));
  (oc.disp.pow(2).mean() + oc.fgbg.abs().mean()).backward();
  (og.disp.pow(2).mean() + og.fgbg.abs().mean()).backward();
  const auto pc = cpu->named_parameters(), pg = gpu->named_parameters();
  for (const auto& p : pc) {
    const torch::Tensor a = p.value().grad(), b = pg[p.key()].grad().to(torch::kCPU);
    const double scale = a.abs().max().item<double>() + 1e-12;
    EXPECT_LT((a - b).abs().max().item<double>() / scale, 1e-3) << p.key();
  }
}

TEST(CudaModel, Bf16AutocastRunsOnTheGpuAndIsRestored) {
  REQUIRE_CUDA();
  model::ModelOptions mo;
  mo.width = 0.25;
  mo.grid_h = mo.grid_w = 64;
  torch::manual_seed(0);
  auto net = model::make_network("weakmotionnet", mo);
  net->to(torch::kCUDA);
  net->eval();
  torch::NoGradGuard ng;
  const torch::Tensor x = (torch::rand({1, 5, 64, 64, 13}) < 0.1).to(torch::kFloat32).to(torch::kCUDA);
  const auto f = model::forward_in_precision(*net, x, false);
  const auto b = model::forward_in_precision(*net, x, true);
  EXPECT_EQ(b.disp.scalar_type(), torch::kFloat32);
  EXPECT_FALSE(compat::autocast_enabled(c10::DeviceType::CUDA));
  EXPECT_LT((b.disp - f.disp).abs().max().item<double>(), 0.05 * (f.disp.abs().max().item<double>() + 1e-3));
  EXPECT_GT((b.disp - f.disp).abs().max().item<double>(), 0.0) << "bf16 changed nothing: autocast did not apply";
}

// NCCL on a GPU: a one-rank group (NCCL wants a GPU a rank, so one GPU holds no two-rank group; the
// two-rank semantics are the Gloo tests') sums, compares and broadcasts GPU tensors and host tensors, and
// the gradient sum and the BatchNorm statistics sum run on GPU tensors, through the NCCL path.
TEST(CudaDistributed, AOneRankNcclGroupReducesGpuAndHostTensors) {
  REQUIRE_CUDA();
  namespace dist = train::dist;
  if (!dist::nccl_built()) GTEST_SKIP() << "this build has no NCCL (see the configure log: nccl.h, nccl-check.log)";
  dist::Env e;
  e.rank = 0, e.world = 1, e.master_addr = "127.0.0.1", e.master_port = dist::free_local_port();
  auto g = dist::Group::connect(e, std::chrono::seconds(60), dist::Backend::kNccl);
  EXPECT_NE(g->backend().find("nccl"), std::string::npos) << g->backend();
  const std::string place = dist::gpu_place(0);  // what auto compares across the ranks
  EXPECT_NE(place.find(':'), std::string::npos) << place;
  std::printf("GPU 0 is at %s; collectives over %s\n", place.c_str(), g->backend().c_str());
  const torch::Device gpu(torch::kCUDA, 0);
  const torch::Tensor x = torch::arange(7, torch::TensorOptions().dtype(torch::kFloat32).device(gpu)) - 3;
  for (int op = 0; op < 4; ++op) {
    std::vector<torch::Tensor> t{x.clone()};
    if (op == 0) g->sum(t);
    if (op == 1) g->max(t);
    if (op == 2) g->min(t);
    if (op == 3) g->broadcast(t, 0);
    EXPECT_TRUE(t[0].is_cuda());
    EXPECT_TRUE(torch::equal(t[0].cpu(), x.cpu())) << op;
  }
  const auto [lo, hi] = dist::range_across(*g, {1.0, 4294967295.0});  // host float64 tensors
  EXPECT_EQ(lo, (std::vector<double>{1.0, 4294967295.0}));
  EXPECT_EQ(hi, lo);
  torch::Tensor p = torch::randn({1000}, torch::TensorOptions().device(gpu)).requires_grad_(true);
  (p * p).sum().backward();
  const torch::Tensor grad = p.grad().clone();
  dist::sum_gradients(*g, {p}, 1024);
  EXPECT_TRUE(torch::equal(p.grad(), grad));
  torch::Tensor stats = torch::full({2, 16}, 0.25, torch::TensorOptions().dtype(torch::kFloat64).device(gpu));
  dist::sum_across(*g)(stats);
  EXPECT_TRUE(torch::equal(stats.cpu(), torch::full({2, 16}, 0.25, torch::kFloat64)));
}
