// Data-parallel pieces: synchronised BatchNorm against LibTorch's BatchNorm on the whole batch (forward,
// running statistics, gradients of input, weight and bias; a stand-in rank that contributes nothing), and
// against finite differences; the rank environment (launcher, torchrun, srun) and its errors; the batch
// shares; the gradient sum and parameter broadcast over a real two-rank Gloo group (two threads).
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <thread>

#include "core/error.hpp"
#include "model/sync_bn.hpp"
#include "support/testing.hpp"
#include "train/distributed.hpp"
#include "train/nccl_backend.hpp"

using namespace motionlab;
namespace dist = motionlab::train::dist;

namespace {

// The tests on a real group: skipped (saying so) in a build without Gloo.
#define REQUIRE_GLOO() \
  if (!dist::gloo_built()) GTEST_SKIP() << "this build has no Gloo (libgloo-dev)"

// Runs fn(group) on two ranks (threads) of a real Gloo group on the loopback.
void on_two_ranks(const std::function<void(dist::Group&)>& fn, dist::Backend backend = dist::Backend::kGloo) {
  const int port = dist::free_local_port();
  std::vector<std::string> errors(2);
  auto rank = [&](int r) {
    try {
      dist::Env e;
      e.rank = r, e.world = 2, e.master_addr = "127.0.0.1", e.master_port = port;
      auto g = dist::Group::connect(e, std::chrono::seconds(20), backend);
      fn(*g);
    } catch (const std::exception& ex) {
      errors[std::size_t(r)] = ex.what();
    }
  };
  std::thread t1(rank, 1);
  rank(0);
  t1.join();
  EXPECT_EQ(errors[0], "");
  EXPECT_EQ(errors[1], "");
}

struct BnCase {
  torch::Tensor x, w, b, gy;
};

BnCase bn_case(std::int64_t n, std::int64_t c, std::int64_t hw) {
  torch::manual_seed(3);
  return {torch::randn({n, c, hw, hw}) * 2 + 0.5, torch::rand({c}) + 0.5, torch::randn({c}), torch::randn({n, c, hw, hw})};
}

// LibTorch's own BatchNorm on the whole batch: output, grads of x, w, b, running mean and var.
std::vector<torch::Tensor> native(const BnCase& k) {
  auto x = k.x.clone().requires_grad_(true), w = k.w.clone().requires_grad_(true), b = k.b.clone().requires_grad_(true);
  auto rm = torch::zeros({k.x.size(1)}), rv = torch::ones({k.x.size(1)});
  auto y = torch::batch_norm(x, w, b, rm, rv, true, 0.1, 1e-5, false);
  (y * k.gy).sum().backward();
  return {y.detach(), x.grad(), w.grad(), b.grad(), rm, rv};
}

}  // namespace

TEST(SyncBatchNorm, OneRankIsLibTorchsBatchNorm) {
  const auto k = bn_case(3, 4, 5);
  const auto ref = native(k);
  auto x = k.x.clone().requires_grad_(true), w = k.w.clone().requires_grad_(true), b = k.b.clone().requires_grad_(true);
  auto rm = torch::zeros({4}), rv = torch::ones({4});
  const model::SumAcrossRanks alone = [](torch::Tensor&) {};
  auto y = model::sync_batch_norm(x, w, b, rm, rv, 0.1, 1e-5, alone);
  (y * k.gy).sum().backward();
  EXPECT_TRUE(torch::allclose(y, ref[0], 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(x.grad(), ref[1], 1e-4, 1e-5));
  EXPECT_TRUE(torch::allclose(w.grad(), ref[2], 1e-4, 1e-4));
  EXPECT_TRUE(torch::allclose(b.grad(), ref[3], 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(rm, ref[4], 1e-6, 1e-6));
  EXPECT_TRUE(torch::allclose(rv, ref[5], 1e-5, 1e-6));
}

TEST(SyncBatchNorm, GradientMatchesFiniteDifferences) {
  const auto k = bn_case(2, 2, 3);
  const model::SumAcrossRanks alone = [](torch::Tensor&) {};
  auto loss_at = [&](const torch::Tensor& x) {
    torch::NoGradGuard ng;
    auto rm = torch::zeros({2}), rv = torch::ones({2});
    return (model::sync_batch_norm(x, k.w, k.b, rm, rv, 0.1, 1e-5, alone) * k.gy).sum().item<double>();
  };
  auto x = k.x.clone().requires_grad_(true);
  auto rm = torch::zeros({2}), rv = torch::ones({2});
  (model::sync_batch_norm(x, k.w, k.b, rm, rv, 0.1, 1e-5, alone) * k.gy).sum().backward();
  for (std::int64_t i : {0, 5, 11, 17, 30, 35}) {
    const double h = 1e-2;
    auto xp = k.x.clone(), xm = k.x.clone();
    xp.view({-1})[i] += h;
    xm.view({-1})[i] -= h;
    const double fd = (loss_at(xp) - loss_at(xm)) / (2 * h);
    EXPECT_NEAR(x.grad().view({-1})[i].item<double>(), fd, 2e-3 + 2e-3 * std::abs(fd)) << i;
  }
}

TEST(SyncBatchNorm, TwoRanksWithHalfTheBatchEachAreTheWholeBatch) {
  REQUIRE_GLOO();
  const auto k = bn_case(4, 3, 6);
  const auto ref = native(k);
  std::vector<std::vector<torch::Tensor>> got(2);
  on_two_ranks([&](dist::Group& g) {
    const std::int64_t r = g.rank();
    auto x = k.x.narrow(0, 2 * r, 2).clone().requires_grad_(true);
    auto w = k.w.clone().requires_grad_(true), b = k.b.clone().requires_grad_(true);
    auto rm = torch::zeros({3}), rv = torch::ones({3});
    const model::SumAcrossRanks sum = dist::sum_across(g);
    auto y = model::sync_batch_norm(x, w, b, rm, rv, 0.1, 1e-5, sum);
    (y * k.gy.narrow(0, 2 * r, 2)).sum().backward();
    // The weight and bias gradients are this rank's share: the gradient sum adds them.
    std::vector<torch::Tensor> wb{w.grad(), b.grad()};
    dist::sum_gradients(g, {w, b});
    got[std::size_t(r)] = {y.detach(), x.grad(), w.grad(), b.grad(), rm, rv};
  });
  ASSERT_EQ(got[0].size(), 6u);
  ASSERT_EQ(got[1].size(), 6u);
  EXPECT_TRUE(torch::allclose(torch::cat({got[0][0], got[1][0]}), ref[0], 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(torch::cat({got[0][1], got[1][1]}), ref[1], 1e-4, 1e-5));
  for (int r = 0; r < 2; ++r) {
    EXPECT_TRUE(torch::allclose(got[std::size_t(r)][2], ref[2], 1e-4, 1e-4)) << r;
    EXPECT_TRUE(torch::allclose(got[std::size_t(r)][3], ref[3], 1e-4, 1e-5)) << r;
    EXPECT_TRUE(torch::allclose(got[std::size_t(r)][4], ref[4], 1e-6, 1e-6)) << r;
    EXPECT_TRUE(torch::allclose(got[std::size_t(r)][5], ref[5], 1e-5, 1e-6)) << r;
  }
}

// A rank with a stand-in batch (the last batch smaller than the ranks): its values stay out of the
// statistics and it gets no gradient, so rank 0 alone computes the one-process result.
TEST(SyncBatchNorm, AStandInRankContributesNothing) {
  REQUIRE_GLOO();
  const auto k = bn_case(2, 3, 4);
  const auto ref = native(k);
  std::vector<torch::Tensor> got;
  std::vector<torch::Tensor> stand_in_grads;
  on_two_ranks([&](dist::Group& g) {
    const bool real = g.rank() == 0;
    auto x = (real ? k.x : k.x.narrow(0, 0, 1) * 100).clone().requires_grad_(true);
    auto w = k.w.clone().requires_grad_(true), b = k.b.clone().requires_grad_(true);
    auto rm = torch::zeros({3}), rv = torch::ones({3});
    const model::SumAcrossRanks sum = dist::sum_across(g);
    auto y = model::sync_batch_norm(x, w, b, rm, rv, 0.1, 1e-5, sum, real);
    ((real ? y * k.gy : y * 0)).sum().backward();
    if (real) got = {y.detach(), x.grad(), w.grad(), b.grad(), rm};
    else stand_in_grads = {x.grad(), w.grad(), b.grad()};
  });
  ASSERT_EQ(got.size(), 5u);
  EXPECT_TRUE(torch::allclose(got[0], ref[0], 1e-5, 1e-5));
  EXPECT_TRUE(torch::allclose(got[1], ref[1], 1e-4, 1e-5));
  EXPECT_TRUE(torch::allclose(got[2], ref[2], 1e-4, 1e-4));
  EXPECT_TRUE(torch::allclose(got[4], ref[4], 1e-6, 1e-6));
  ASSERT_EQ(stand_in_grads.size(), 3u);
  for (const auto& t : stand_in_grads) EXPECT_EQ(t.abs().max().item<float>(), 0.0f);
}

TEST(Distributed, GradientsAreSummedAndParametersBroadcast) {
  REQUIRE_GLOO();
  on_two_ranks([](dist::Group& g) {
    torch::manual_seed(10 + g.rank());  // different weights on each rank until the broadcast
    torch::nn::Linear lin(4, 3);
    torch::nn::BatchNorm1d bn(3);
    bn->running_mean.fill_(double(g.rank()));
    dist::broadcast_module(g, *lin);
    dist::broadcast_module(g, *bn);
    EXPECT_EQ(bn->running_mean[0].item<float>(), 0.0f);
    dist::check_in_sync(g, *lin, "after the broadcast");
    // Rank r's gradient of the weight is r + 1 everywhere; the bias has none (counts as zeros).
    lin->weight.mutable_grad() = torch::full_like(lin->weight, double(g.rank() + 1));
    dist::sum_gradients(g, {lin->weight, lin->bias}, 8);  // 8 bytes: one parameter per bucket
    EXPECT_TRUE(torch::equal(lin->weight.grad(), torch::full_like(lin->weight, 3.0)));
    EXPECT_TRUE(torch::equal(lin->bias.grad(), torch::zeros_like(lin->bias)));
    // Ranks that disagree are found.
    if (g.rank() == 1) {
      torch::NoGradGuard ng;
      lin->weight[0][0] += 1;
    }
    std::string err;
    try {
      dist::check_in_sync(g, *lin, "after step 3");
    } catch (const RuntimeFailure& e) {
      err = e.what();
    }
    EXPECT_NE(err.find("the ranks' parameters differ after step 3"), std::string::npos) << err;
  });
}

TEST(Distributed, BatchSharesCoverTheBatchContiguously) {
  for (std::size_t n : {0u, 1u, 2u, 5u, 16u})
    for (int w : {1, 2, 3, 4}) {
      std::size_t next = 0;
      for (int r = 0; r < w; ++r) {
        const auto [b, e] = dist::shard(n, r, w);
        EXPECT_EQ(b, next);
        EXPECT_LE(e - b, n / std::size_t(w) + 1);
        EXPECT_GE(e - b, n / std::size_t(w));
        next = e;
      }
      EXPECT_EQ(next, n);
    }
}

TEST(Distributed, RanksComeFromTheLauncherTorchrunOrSrun) {
  auto e = dist::env_from({});
  EXPECT_EQ(e.world, 1);
  e = dist::env_from({{"RANK", "1"}, {"WORLD_SIZE", "4"}, {"LOCAL_RANK", "1"}, {"MASTER_ADDR", "node7"}, {"MASTER_PORT", "29400"}});
  EXPECT_EQ(e.rank, 1);
  EXPECT_EQ(e.world, 4);
  EXPECT_EQ(e.master_addr, "node7");
  EXPECT_EQ(e.master_port, 29400);
  // An srun step of 8 tasks; the batch script (no step) is one process.
  e = dist::env_from({{"SLURM_PROCID", "5"}, {"SLURM_STEP_NUM_TASKS", "8"}, {"SLURM_LOCALID", "1"},
                      {"SLURM_LAUNCH_NODE_IPADDR", "10.0.0.2"}, {"SLURM_JOB_ID", "123456"}});
  EXPECT_EQ(e.rank, 5);
  EXPECT_EQ(e.world, 8);
  EXPECT_EQ(e.local_rank, 1);
  EXPECT_EQ(e.master_addr, "10.0.0.2");
  EXPECT_EQ(e.master_port, 29500 + 123456 % 20000);
  EXPECT_EQ(dist::env_from({{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "8"}}).world, 1);
  auto bad = [](std::map<std::string, std::string> v) { return test::input_error_of([&] { dist::env_from(v); }); };
  EXPECT_NE(bad({{"RANK", "2"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "1"}}).find("RANK=2 is not an integer in [0, 1]"),
            std::string::npos);
  EXPECT_NE(bad({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "http"}}).find("MASTER_PORT=http"),
            std::string::npos);
  EXPECT_NE(bad({{"RANK", "0"}}).find("WORLD_SIZE is not set"), std::string::npos);
  EXPECT_NE(bad({{"SLURM_PROCID", "0"}, {"SLURM_STEP_NUM_TASKS", "2"}}).find("SLURM_LAUNCH_NODE_IPADDR"), std::string::npos);
}

// --dist-backend: what the build or the machine lacks is one error naming the option, before any rank
// starts; auto takes what there is. (NCCL itself runs in scripts/device-check.sh: CudaDistributed.*.)
TEST(Distributed, ABackendTheBuildOrMachineLacksIsOneErrorNamingTheOption) {
  if (!dist::nccl_built())
    EXPECT_NE(test::input_error_of([] { dist::check_backend(dist::Backend::kNccl); })
                  .find("--dist-backend nccl: this motionlab was built without NCCL"),
              std::string::npos);
  else if (!torch::cuda::is_available())
    EXPECT_NE(test::input_error_of([] { dist::check_backend(dist::Backend::kNccl); }).find("no CUDA device"), std::string::npos);
  if (!dist::gloo_built())
    EXPECT_NE(test::input_error_of([] { dist::check_backend(dist::Backend::kGloo); }).find("--dist-backend gloo"),
              std::string::npos);
  else
    EXPECT_NO_THROW(dist::check_backend(dist::Backend::kGloo));
  EXPECT_NO_THROW(dist::check_backend(dist::Backend::kAuto));
}

// auto: Gloo alone where there is no GPU (or no NCCL); NCCL joins for GPU tensors where both are.
TEST(Distributed, AutoTakesNcclForGpuTensorsOnlyWhereThereAreBoth) {
  REQUIRE_GLOO();
  const bool both = dist::nccl_built() && torch::cuda::is_available();
  on_two_ranks([both](dist::Group& g) { EXPECT_EQ(g.backend(), both ? "nccl (GPU tensors) and gloo (host tensors)" : "gloo"); },
               dist::Backend::kAuto);
  // Host tensors take Gloo either way: the sum is right.
  on_two_ranks(
      [](dist::Group& g) {
        std::vector<torch::Tensor> t{torch::full({3}, double(g.rank() + 1), torch::kFloat64)};
        g.sum(t);
        EXPECT_TRUE(torch::equal(t[0], torch::full({3}, 3.0, torch::kFloat64)));
      },
      dist::Backend::kAuto);
}

// How the ranks decide on NCCL under auto: only when each has a GPU of its own, and all alike.
TEST(Distributed, RanksAgreeWhetherEachHasSomethingOfItsOwn) {
  REQUIRE_GLOO();
  on_two_ranks([](dist::Group& g) {
    EXPECT_TRUE(g.distinct_across(g.rank() == 0 ? "node0 0000:1b:00" : "node0 0000:1c:00"));
    EXPECT_FALSE(g.distinct_across("node0 0000:1b:00"));                              // one GPU for both
    EXPECT_FALSE(g.distinct_across(g.rank() == 0 ? "" : "node1 0000:1b:00"));         // a rank on the CPU
    EXPECT_TRUE(g.distinct_across(g.rank() == 0 ? "node0 0000:1b:00" : "node1 0000:1b:00"));  // two nodes
  });
}
