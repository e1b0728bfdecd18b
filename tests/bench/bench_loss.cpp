// RCCD + smoothness, forward + backward, on the paper's 256 x 256 grid with N FG points per frame.
// Run: build/release/tests/bench_loss --benchmark_filter=BM_RCCDSmooth
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include "calibration.hpp"
#include "core/process.hpp"
#include "loss/motion_loss.hpp"
#include "loss/nn.hpp"
#include "loss/nn_dense.hpp"

using namespace motionlab;

namespace {

// FG points on 40 box-shaped objects spread over the grid; each frame moves the objects by up to 1 m.
torch::Tensor objects(int n, double shift, std::uint64_t seed) {
  torch::manual_seed(seed);
  const int k = 40;
  torch::Tensor centres = torch::rand({k, 3}) * 50 - 25;
  centres.select(1, 2).fill_(-1.0);
  torch::Tensor vel = torch::randn({k, 3}) * 0.5;
  vel.select(1, 2).zero_();
  torch::manual_seed(seed + 1000 + std::uint64_t(shift * 10 + 10));
  const torch::Tensor which = torch::randint(0, k, {n}, torch::kInt64);
  const torch::Tensor local = (torch::rand({n, 3}) - 0.5) * torch::tensor({4.0f, 2.0f, 1.5f});
  return centres.index_select(0, which) + shift * vel.index_select(0, which) + local;
}

void rccd_smooth(benchmark::State& state, int threads) {
  const int n = int(state.range(0));
  at::set_num_threads(threads);
  loss::MotionLossSample s;
  s.past = objects(n, -1.0, 1);
  s.current = objects(n, 0.0, 1);
  s.future = objects(n, 1.0, 1);
  const loss::MotionLossOptions o = loss::loss_presets().get("rccd_smooth").options;
  const data::BevGrid grid;
  torch::Tensor disp = (0.2 * torch::randn({1, 2, 256, 256})).requires_grad_(true);
  for (auto _ : state) {
    disp.mutable_grad() = torch::Tensor();
    auto r = loss::motion_loss(disp, {s}, o, grid, 20, 2);
    r.total.backward();
    benchmark::DoNotOptimize(disp.grad().data_ptr());
  }
  state.SetItemsProcessed(state.iterations() * n);
  at::set_num_threads(2);
}
void BM_RCCDSmooth(benchmark::State& state) { rccd_smooth(state, 2); }
BENCHMARK(BM_RCCDSmooth)->Arg(6000)->Arg(12000)->Arg(48000)->Unit(benchmark::kMillisecond)->UseRealTime();
// The same on one thread: what the loss costs a one-thread sweep job, and how much its second thread buys.
void BM_RCCDSmooth_1thread(benchmark::State& state) { rccd_smooth(state, 1); }
BENCHMARK(BM_RCCDSmooth_1thread)->Arg(12000)->Unit(benchmark::kMillisecond)->UseRealTime();

// One Chamfer direction's neighbour search at N points per frame: the KD-tree (build + query, 2 threads)
// against the dense brute force that the GPU path uses (on the CPU here; on a GPU in scripts/device-check.sh).
void BM_NearestKdTree(benchmark::State& state) {
  const int n = int(state.range(0));
  const torch::Tensor p = objects(n, 1.0, 1).contiguous(), q = objects(n, 0.0, 1).contiguous();
  std::vector<std::int64_t> idx(static_cast<std::size_t>(n));
  for (auto _ : state) {
    loss::PointIndex index(p.data_ptr<float>(), std::size_t(n));
    index.nearest(q.data_ptr<float>(), std::size_t(n), idx.data(), nullptr, 2);
    benchmark::DoNotOptimize(idx.data());
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_NearestKdTree)->Arg(12000)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_NearestDense(benchmark::State& state) {
  const int n = int(state.range(0));
  at::set_num_threads(2);
  const torch::Tensor p = objects(n, 1.0, 1), q = objects(n, 0.0, 1);
  for (auto _ : state) {
    auto r = loss::nearest_dense(p, q);
    benchmark::DoNotOptimize(r.first.data_ptr());
  }
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_NearestDense)->Arg(12000)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  motionlab::reexec_with_passive_openmp(argv);  // as the CLI computes (core/process.hpp)
  motionlab::tune_allocator();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

// RCCD + smoothness at N points per frame with the loss on a GPU (the dense neighbour search there), beside
// BM_RCCDSmooth's CPU figure; the loss's relative difference to the CPU value is a counter. Skips without
// a CUDA device.
void BM_RCCDSmoothCuda(benchmark::State& state) {
  if (!torch::cuda::is_available()) {
    state.SkipWithError("no CUDA device");
    return;
  }
  const int n = int(state.range(0));
  loss::MotionLossSample s;
  s.past = objects(n, -1.0, 1);
  s.current = objects(n, 0.0, 1);
  s.future = objects(n, 1.0, 1);
  const loss::MotionLossOptions o = loss::loss_presets().get("rccd_smooth").options;
  const data::BevGrid grid;
  const torch::Tensor host = 0.2 * torch::randn({1, 2, 256, 256});
  const double cpu = loss::motion_loss(host, {s}, o, grid, 20, 2).total.item<double>();
  torch::Tensor disp = host.to(torch::kCUDA).requires_grad_(true);
  double value = 0;
  for (auto _ : state) {
    disp.mutable_grad() = torch::Tensor();
    auto r = loss::motion_loss(disp, {s}, o, grid, 20, 2);
    r.total.backward();
    value = r.total.item<double>();  // synchronises
  }
  state.counters["rel_diff_to_cpu"] = std::abs(value - cpu) / std::abs(cpu);
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_RCCDSmoothCuda)->Arg(12000)->Unit(benchmark::kMillisecond)->UseRealTime();
