// Synthetic generator: simulating one sweep (world primitives at t, sector bins, 34k rays) at the `cpu`
// profile's scene density, on one thread and as two sweeps in parallel on 2 threads (how `data synth`
// uses the cores: one scene per thread). Run: build/release/tests/bench_synth
#include <benchmark/benchmark.h>

#include <thread>

#include "core/process.hpp"
#include "data/synth/synth.hpp"

using namespace motionlab;
using namespace motionlab::data::synth;

namespace {

const World& world() {
  static const World w = [] {
    const auto& p = synth_profiles().get("cpu");
    SceneOptions so = p.scene;
    so.duration_s = p.duration_s;
    return World(scene_seed(0, 0), so);
  }();
  return w;
}

// Arg: threads (each simulates its own sweeps, as scenes do in `data synth`).
void BM_SimulateSweep(benchmark::State& state) {
  const auto& spec = synth_profiles().get("cpu").lidar;
  const int threads = int(state.range(0));
  std::size_t points = 0;
  int k = 0;
  for (auto _ : state) {
    std::vector<std::thread> pool;
    std::vector<std::size_t> n(static_cast<std::size_t>(threads));
    for (int i = 0; i < threads; ++i) {
      const double t = 0.05 * double((k + i) % 160);
      pool.emplace_back([&, i, t] { n[std::size_t(i)] = simulate_sweep(world(), t, sensor_pose(world().ego_pose(t)), spec, 1).size(); });
    }
    for (auto& th : pool) th.join();
    for (auto v : n) points += v;
    k += threads;
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * threads);  // items = sweeps
  state.counters["points_per_sweep"] = double(points) / double(state.iterations() * threads);
  state.counters["sweeps_per_s"] = benchmark::Counter(double(state.iterations() * threads), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_SimulateSweep)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  motionlab::reexec_with_passive_openmp(argv);  // as the CLI computes (core/process.hpp)
  motionlab::tune_allocator();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
