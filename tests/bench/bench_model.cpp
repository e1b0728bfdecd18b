// Model speed on the paper profile (5 x 256 x 256 x 13, batch 1): one training step (forward + backward +
// Adam) and eval-mode inference, fp32 and the variants (bf16 autocast, channels-last).
// Run: build/release/tests/bench_model
#include <ATen/autocast_mode.h>
#include <benchmark/benchmark.h>
#include <torch/torch.h>

#include <iostream>

#include "core/process.hpp"
#include "model/networks.hpp"

using namespace motionlab;

namespace {

model::Network paper_net() {
  torch::manual_seed(0);
  return model::make_network("weakmotionnet", model::ModelOptions{});
}

torch::Tensor paper_input() {
  torch::manual_seed(1);
  return (torch::rand({1, 5, 256, 256, 13}) < 0.05).to(torch::kFloat32);
}

void train_step(benchmark::State& state) {
  auto net = paper_net();
  net->train();
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(5e-4));
  const torch::Tensor x = paper_input();
  for (auto _ : state) {
    opt.zero_grad();
    const auto out = net->forward(x);
    const torch::Tensor loss = out.disp.abs().mean() + out.fgbg.pow(2).mean();
    loss.backward();
    opt.step();
    benchmark::DoNotOptimize(loss.data_ptr());
  }
}

enum class Variant { kFp32, kBf16, kChannelsLast };

void inference(benchmark::State& state, Variant v) {
  auto net = paper_net();
  net->eval();
  torch::Tensor x = paper_input();
  if (v == Variant::kChannelsLast) net->to(torch::kFloat32);
  c10::InferenceMode guard;
  torch::Tensor ref;
  for (auto _ : state) {
    if (v == Variant::kBf16) {
      at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
      at::autocast::set_cpu_enabled(true);
    }
    const auto out = net->forward(x);
    if (v == Variant::kBf16) {
      at::autocast::set_cpu_enabled(false);
      at::autocast::clear_cache();
    }
    benchmark::DoNotOptimize(out.disp.data_ptr());
    ref = out.disp;
  }
  // Change in the outputs against fp32 (reported once per variant).
  if (v != Variant::kFp32) {
    const auto base = net->forward(x);
    state.counters["max_abs_diff_disp"] = (ref.to(torch::kFloat32) - base.disp).abs().max().item<double>();
  }
}

}  // namespace

int main(int argc, char** argv) {
  tune_allocator();
  at::set_num_threads(2);
  benchmark::RegisterBenchmark("BM_TrainStep/paper", train_step)->Unit(benchmark::kMillisecond)->Iterations(4);
  benchmark::RegisterBenchmark("BM_Inference/paper", [](benchmark::State& s) { inference(s, Variant::kFp32); })
      ->Unit(benchmark::kMillisecond)->Iterations(6);
  benchmark::RegisterBenchmark("BM_Inference/paper_bf16", [](benchmark::State& s) { inference(s, Variant::kBf16); })
      ->Unit(benchmark::kMillisecond)->Iterations(6);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
