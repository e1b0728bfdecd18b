// Model speed on the paper profile (5 x 256 x 256 x 13, batch 1): one training step (forward + backward +
// Adam) and eval-mode inference, fp32 and the variants (bf16 autocast, channels-last); and the cpu
// profile's training step (4 x 5 x 128 x 128 x 13, half width) in fp32 and bf16 (train.precision), and one
// full-resolution 3x3 convolution of that step (20 x C x 128 x 128 -> 16) forward + backward, NCHW or
// channels-last, fp32 or bf16, with or without the input gradient.
// BM_TrainStep/paper_cuda, paper_cuda_bf16: the paper step at batch 16 with its loss on a GPU (skipped
// without one; scripts/device-check.sh runs them).
// BM_TrainStep/paper_ddp2: the paper step data-parallel over 2 ranks (Gloo on the loopback, one thread
// each, one sample each: a global batch of 2), synchronised BatchNorm and the gradient sum included; the
// second rank is this binary started again (MOTIONLAB_BENCH_RANK=1). items_per_second counts samples, so
// it compares with BM_TrainStep/paper (one process, 2 threads, batch 1) and paper_1thread.
// PROFILE_TRACE=PREFIX writes a Chrome trace of one cpu-profile training step (the second) to
// PREFIX_fp32.json / _bf16.json.
// Run: build/release/tests/bench_model
#include <benchmark/benchmark.h>
#include <torch/torch.h>
#include <torch/csrc/autograd/profiler_legacy.h>

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <future>
#include <iostream>

#include "calibration.hpp"
#include "core/process.hpp"
#include "loss/motion_loss.hpp"
#include "model/networks.hpp"
#include "model/sync_bn.hpp"
#include "train/distributed.hpp"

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

// The cpu profile's motion step: 128 x 128 grid, half width, batch 4.
model::Network cpu_net() {
  torch::manual_seed(0);
  model::ModelOptions o;
  o.width = 0.5;
  o.grid_h = o.grid_w = 128;
  return model::make_network("weakmotionnet", o);
}

torch::Tensor cpu_input() {
  torch::manual_seed(1);
  return (torch::rand({4, 5, 128, 128, 13}) < 0.05).to(torch::kFloat32);
}

void train_step(benchmark::State& state, model::FastPath fast = {}, bool cpu_profile = false, bool bf16 = false) {
  auto net = cpu_profile ? cpu_net() : paper_net();
  net->set_fast_path(fast);
  net->train();
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(5e-4));
  const torch::Tensor x = cpu_profile ? cpu_input() : paper_input();
  auto step = [&] {
    const auto out = model::forward_in_precision(*net, x, bf16);
    const torch::Tensor loss =
        out.disp.to(torch::kFloat32).abs().mean() + out.fgbg.to(torch::kFloat32).pow(2).mean();
    loss.backward();
    return loss;
  };
  step();  // warm-up: oneDNN builds its kernels on the first call
  if (const char* tr = std::getenv("PROFILE_TRACE")) {
    opt.zero_grad(); step(); opt.step();  // warm: the first step's allocations and oneDNN primitives
    torch::autograd::profiler::RecordProfile guard(std::string(tr) + (bf16 ? "_bf16" : "_fp32") + ".json");
    opt.zero_grad(); step(); opt.step();
  }
  for (auto _ : state) {
    opt.zero_grad();
    const torch::Tensor loss = step();
    opt.step();
    benchmark::DoNotOptimize(loss.data_ptr());
  }
  state.SetItemsProcessed(std::int64_t(state.iterations()) * x.size(0));
}

// One data-parallel paper step on `g`: forward and backward with synchronised BatchNorm, the loss scaled
// by this rank's share, the gradient sum, Adam.
void ddp_step(train::dist::Group& g, model::Network& net, torch::optim::Adam& opt, const torch::Tensor& x) {
  opt.zero_grad();
  {
    model::SyncBatchNormScope scope(train::dist::sum_across(g));
    const auto out = net->forward(x);
    const torch::Tensor loss = out.disp.abs().mean() + out.fgbg.pow(2).mean();
    (loss / double(g.world())).backward();
  }
  train::dist::sum_gradients(g, net->parameters());
  opt.step();
}

// Rank 1 of BM_TrainStep/paper_ddp2: steps while rank 0 says so.
int ddp_worker() {
  at::set_num_threads(1);
  auto g = train::dist::Group::connect(train::dist::env_from_environment(), std::chrono::seconds(120));
  auto net = paper_net();
  net->train();
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(5e-4));
  train::dist::broadcast_module(*g, *net);
  const torch::Tensor x = paper_input();
  for (;;) {
    std::vector<torch::Tensor> go{torch::zeros({1})};
    g->broadcast(go);
    if (go[0].item<float>() == 0) return 0;
    ddp_step(*g, net, opt, x);
  }
}

void train_step_ddp2(benchmark::State& state) {
  const int port = train::dist::free_local_port();
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) _exit(127);
    ::setenv("MOTIONLAB_BENCH_RANK", "1", 1);
    ::setenv("RANK", "1", 1);
    ::setenv("WORLD_SIZE", "2", 1);
    ::setenv("MASTER_ADDR", "127.0.0.1", 1);
    ::setenv("MASTER_PORT", std::to_string(port).c_str(), 1);
    ::execl("/proc/self/exe", "bench_model", static_cast<char*>(nullptr));
    _exit(127);
  }
  const int threads = at::get_num_threads();
  at::set_num_threads(1);
  train::dist::Env env;
  env.rank = 0, env.world = 2, env.master_addr = "127.0.0.1", env.master_port = port;
  auto g = train::dist::Group::connect(env, std::chrono::seconds(120));
  auto net = paper_net();
  net->train();
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(5e-4));
  train::dist::broadcast_module(*g, *net);
  const torch::Tensor x = paper_input();
  auto go = [&](float v) {
    std::vector<torch::Tensor> t{torch::full({1}, v)};
    g->broadcast(t);
  };
  go(1);
  ddp_step(*g, net, opt, x);  // warm-up
  for (auto _ : state) {
    go(1);
    ddp_step(*g, net, opt, x);
  }
  go(0);
  int st = 0;
  ::waitpid(pid, &st, 0);
  at::set_num_threads(threads);
  state.SetItemsProcessed(std::int64_t(state.iterations()) * 2);
}

// The paper-profile training step on a GPU: batch 16 at 256 x 256 x 13, RCCD + smoothness on 12k points
// per frame and sample (the dense neighbour search on the GPU), Adam; fp32 or bf16. The next batch is
// assembled on a host thread (pinned memory, as the trainer does) while this one trains; `data_wait_share`
// is the part of the step spent waiting for it. Skips without a CUDA device.
void train_step_cuda(benchmark::State& state, bool bf16) {
  if (!torch::cuda::is_available()) {
    state.SkipWithError("no CUDA device");
    return;
  }
  const torch::Device dev(torch::kCUDA, 0);
  auto net = paper_net();
  net->to(dev);
  net->train();
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(5e-4));
  const int batch = 16, points = 12000;
  const loss::MotionLossOptions lo = loss::loss_presets().get("rccd_smooth").options;
  const data::BevGrid grid;
  auto make = [&](int seed) {
    torch::manual_seed(std::uint64_t(seed));
    std::vector<loss::MotionLossSample> samples(static_cast<std::size_t>(batch));
    for (auto& s : samples) {
      s.past = torch::rand({points, 3}) * 60 - 30;
      s.current = s.past + 0.1 * torch::randn({points, 3});
      s.future = s.current + 0.1 * torch::randn({points, 3});
    }
    torch::Tensor bev = (torch::rand({batch, 5, 256, 256, 13}) < 0.05).to(torch::kFloat32).pin_memory();
    return std::make_pair(bev, samples);
  };
  auto step = [&](std::pair<torch::Tensor, std::vector<loss::MotionLossSample>>& b) {
    opt.zero_grad();
    const auto out = model::forward_in_precision(*net, b.first.to(dev, /*non_blocking=*/true), bf16);
    auto r = loss::motion_loss(out.disp, b.second, lo, grid, 20, 2);
    r.total.backward();
    opt.step();
    return r.total.item<double>();  // synchronises
  };
  auto first = make(0);
  step(first);  // warm-up
  std::future<std::pair<torch::Tensor, std::vector<loss::MotionLossSample>>> next = std::async(std::launch::async, make, 1);
  double wait_s = 0, total_s = 0;
  int seed = 2;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto b = next.get();
    const auto t1 = std::chrono::steady_clock::now();
    next = std::async(std::launch::async, make, seed++);
    benchmark::DoNotOptimize(step(b));
    wait_s += std::chrono::duration<double>(t1 - t0).count();
    total_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  next.wait();
  state.counters["data_wait_share"] = total_s > 0 ? wait_s / total_s : 0;
  state.SetItemsProcessed(std::int64_t(state.iterations()) * batch);
}

enum class Variant { kFp32, kBf16, kFast };

void inference(benchmark::State& state, Variant v, model::FastPath fast = {}, bool cpu_profile = false) {
  auto net = cpu_profile ? cpu_net() : paper_net();
  net->set_fast_path({false, false, false});  // the reference computation first
  net->eval();
  torch::Tensor x = cpu_profile ? cpu_input() : paper_input();
  // Non-trivial BatchNorm statistics, so that folding has something to fold.
  for (auto& b : net->named_buffers())
    if (b.key().find("running_var") != std::string::npos) b.value().uniform_(0.5, 2.0);
  c10::InferenceMode guard;
  torch::Tensor base_disp;
  if (v != Variant::kFp32) base_disp = net->forward(x).disp.clone();
  net->set_fast_path(fast);
  net->forward(x);  // warm-up
  torch::Tensor ref;
  for (auto _ : state) {
    const auto out = model::forward_in_precision(*net, x, v == Variant::kBf16);
    benchmark::DoNotOptimize(out.disp.data_ptr());
    ref = out.disp;
  }
  // Change in the outputs against the reference fp32 computation.
  if (v != Variant::kFp32)
    state.counters["max_abs_diff_disp"] = (ref.to(torch::kFloat32) - base_disp).abs().max().item<double>();
}

void conv_step(benchmark::State& state, bool cl, bool bf16, bool input_grad, int cin) {
  torch::manual_seed(0);
  auto conv = torch::nn::Conv2d(torch::nn::Conv2dOptions(cin, 16, 3).padding(1));
  auto x = torch::rand({20, cin, 128, 128});
  if (cl) x = x.contiguous(at::MemoryFormat::ChannelsLast);
  if (bf16) {
    x = x.to(torch::kBFloat16);
    conv->to(torch::kBFloat16);
  }
  x.set_requires_grad(input_grad);
  for (auto _ : state) {
    auto y = conv->forward(x);
    y.sum().backward();
  }
}
}  // namespace

int main(int argc, char** argv) {
  motionlab::reexec_with_passive_openmp(argv);  // as the CLI computes (core/process.hpp)
  motionlab::tune_allocator();
  if (std::getenv("MOTIONLAB_BENCH_RANK")) return ddp_worker();
  at::set_num_threads(2);
  benchmark::RegisterBenchmark("BM_TrainStep/paper_reference", [](benchmark::State& s) {
    train_step(s, {false, false, false});
  })->Unit(benchmark::kMillisecond)->Iterations(4);
  benchmark::RegisterBenchmark("BM_TrainStep/paper", [](benchmark::State& s) { train_step(s); })->Unit(benchmark::kMillisecond)->Iterations(4);
  benchmark::RegisterBenchmark("BM_TrainStep/paper_1thread", [](benchmark::State& s) {
    at::set_num_threads(1);
    train_step(s);
    at::set_num_threads(2);
  })->Unit(benchmark::kMillisecond)->Iterations(4);
  // bf16 autocast at the paper's input: native on AVX512-BF16 / AMX CPUs, emulated by oneDNN elsewhere.
  benchmark::RegisterBenchmark("BM_TrainStep/paper_bf16", [](benchmark::State& s) { train_step(s, {}, false, true); })
      ->Unit(benchmark::kMillisecond)->Iterations(4);
  benchmark::RegisterBenchmark("BM_TrainStep/paper_ddp2", train_step_ddp2)->Unit(benchmark::kMillisecond)->Iterations(4);
  benchmark::RegisterBenchmark("BM_TrainStep/paper_cuda", [](benchmark::State& s) { train_step_cuda(s, false); })
      ->Unit(benchmark::kMillisecond)->Iterations(10)->UseRealTime();
  benchmark::RegisterBenchmark("BM_TrainStep/paper_cuda_bf16", [](benchmark::State& s) { train_step_cuda(s, true); })
      ->Unit(benchmark::kMillisecond)->Iterations(10)->UseRealTime();
  benchmark::RegisterBenchmark("BM_Inference/paper_reference",
                               [](benchmark::State& s) { inference(s, Variant::kFp32, {false, false, false}); })
      ->Unit(benchmark::kMillisecond)->Iterations(6);
  benchmark::RegisterBenchmark("BM_Inference/paper", [](benchmark::State& s) { inference(s, Variant::kFast); })
      ->Unit(benchmark::kMillisecond)->Iterations(6);
  benchmark::RegisterBenchmark("BM_Inference/paper_bf16", [](benchmark::State& s) { inference(s, Variant::kBf16); })
      ->Unit(benchmark::kMillisecond)->Iterations(6);
  // The cpu profile's input (batch 4, half width), as `train` evaluates it.
  benchmark::RegisterBenchmark("BM_Inference/cpu", [](benchmark::State& s) { inference(s, Variant::kFast, {}, true); })
      ->Unit(benchmark::kMillisecond)->Iterations(6);
  benchmark::RegisterBenchmark("BM_Inference/cpu_bf16", [](benchmark::State& s) { inference(s, Variant::kBf16, {}, true); })
      ->Unit(benchmark::kMillisecond)->Iterations(6);
  const std::vector<std::pair<std::string, model::FastPath>> fast = {
      {"channels_last", {false, true, false}},
      {"fold_bn", {false, false, true}},
      {"all", {true, true, true}}};
  for (const auto& [name, fp] : fast) {
    benchmark::RegisterBenchmark(("BM_Inference/paper_" + name).c_str(),
                                 [fp = fp](benchmark::State& s) { inference(s, Variant::kFast, fp); })
        ->Unit(benchmark::kMillisecond)->Iterations(6);
  }
  benchmark::RegisterBenchmark("BM_Inference/paper_all_bf16", [](benchmark::State& s) {
    inference(s, Variant::kBf16, {true, true, true});
  })->Unit(benchmark::kMillisecond)->Iterations(6);
  benchmark::RegisterBenchmark("BM_TrainStep/paper_channels_last", [](benchmark::State& s) {
    train_step(s, {false, true, false});
  })->Unit(benchmark::kMillisecond)->Iterations(4);
  benchmark::RegisterBenchmark("BM_TrainStep/cpu", [](benchmark::State& s) { train_step(s, {}, true); })
      ->Unit(benchmark::kMillisecond)->Iterations(6);
  benchmark::RegisterBenchmark("BM_TrainStep/cpu_bf16", [](benchmark::State& s) { train_step(s, {}, true, true); })
      ->Unit(benchmark::kMillisecond)->Iterations(6);
  // One thread, as each job of a `sweep run --jobs 2` on a 2-core machine trains.
  benchmark::RegisterBenchmark("BM_TrainStep/cpu_1thread", [](benchmark::State& s) {
    at::set_num_threads(1);
    train_step(s, {}, true);
    at::set_num_threads(2);
  })->Unit(benchmark::kMillisecond)->Iterations(6);
  benchmark::RegisterBenchmark("BM_TrainStep/cpu_bf16_1thread", [](benchmark::State& s) {
    at::set_num_threads(1);
    train_step(s, {}, true, true);
    at::set_num_threads(2);
  })->Unit(benchmark::kMillisecond)->Iterations(6);
  benchmark::RegisterBenchmark("BM_TrainStep/cpu_channels_last", [](benchmark::State& s) {
    train_step(s, {false, true, false}, true, false);
  })->Unit(benchmark::kMillisecond)->Iterations(6);
  benchmark::RegisterBenchmark("BM_TrainStep/cpu_reference", [](benchmark::State& s) {
    train_step(s, {false, false, false}, true, false);
  })->Unit(benchmark::kMillisecond)->Iterations(6);
  benchmark::RegisterBenchmark("BM_TrainStep/cpu_channels_last_bf16", [](benchmark::State& s) {
    train_step(s, {false, true, false}, true, true);
  })->Unit(benchmark::kMillisecond)->Iterations(6);
  for (int cin : {13, 16})
    for (bool cl : {false, true})
      for (bool bf : {false, true})
        for (bool ig : {false, true}) {
          const std::string name = "BM_ConvStep/cin" + std::to_string(cin) + (cl ? "_channels_last" : "") +
                                   (bf ? "_bf16" : "") + (ig ? "_input_grad" : "");
          benchmark::RegisterBenchmark(name.c_str(), [=](benchmark::State& s) { conv_step(s, cl, bf, ig, cin); })
              ->Unit(benchmark::kMillisecond)->Iterations(5);
        }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
