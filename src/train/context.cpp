#include "train/context.hpp"

#include <algorithm>
#include <random>

#include <spdlog/spdlog.h>
#include <torch/cuda.h>
#include <torch/version.h>

#include "core/cpu.hpp"
#include "core/error.hpp"
#include "core/threads.hpp"
#include "core/torch_compat.hpp"
#include "data/cache.hpp"
#include "data/sample_record.hpp"
#include "train/distributed.hpp"
#include "train/method.hpp"

namespace motionlab::train {

std::uint64_t mix(std::uint64_t a, std::uint64_t b) {
  std::uint64_t z = a * 0x9E3779B97F4A7C15ull + b + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

std::uint64_t str_hash(const std::string& s) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
  return h;
}

int rank_cuda_index(int index, int local_rank, int count) {
  if (index >= 0) return index;
  return count > 0 ? std::max(0, local_rank) % count : 0;
}

torch::Device resolve_device(const std::string& name, int local_rank) {
  const bool has_cuda = torch::cuda::is_available();
  if (name == "auto" && !has_cuda) return torch::Device(torch::kCPU);
  if (name == "cpu") return torch::Device(torch::kCPU);
  int index = -1;
  if (name != "cuda" && name != "auto") {
    std::size_t used = 0;
    try {
      if (name.rfind("cuda:", 0) != 0) throw std::invalid_argument(name);
      index = std::stoi(name.substr(5), &used);
      if (used != name.size() - 5 || index < 0) throw std::invalid_argument(name);
    } catch (const std::exception&) {
      throw InputError("runtime.device: '" + name + "' is not auto, cpu, cuda or cuda:N");
    }
  }
  if (!has_cuda)
    throw InputError("runtime.device: " + name + ", but this LibTorch " + std::string(TORCH_VERSION) +
                     " sees no CUDA device (Debian's libtorch-dev is CPU-only; build against a CUDA LibTorch, "
                     "or use runtime.device=cpu)");
  const int count = int(torch::cuda::device_count());
  if (index >= count)
    throw InputError("runtime.device: " + name + ", but LibTorch sees " + std::to_string(count) + " CUDA device" +
                     (count == 1 ? "" : "s"));
  return torch::Device(torch::kCUDA, static_cast<c10::DeviceIndex>(rank_cuda_index(index, local_rank, count)));
}

model::NetOutput forward(const Context& c, model::NetworkImpl& net, const torch::Tensor& x) {
  return model::forward_in_precision(net, x.to(c.device, /*non_blocking=*/true), c.cfg.train.precision == "bf16");
}

model::ModelOptions model_options(const Context& c, bool single_frame) {
  model::ModelOptions o;
  o.frames = single_frame ? 1 : c.cfg.data.num_frames;
  o.height_channels = int(c.grid.size_z());
  o.width = c.cfg.model.width;
  o.grid_h = int(c.grid.size_x());
  o.grid_w = int(c.grid.size_y());
  o.future_steps = c.cfg.data.future_sweeps;
  return o;
}

Context make_context(const config::ResolvedExperiment& exp, const std::filesystem::path& cache_override) {
  check_experiment(exp);
  pin_cpu_isa(exp.config.runtime.cpu_isa);  // before any torch operation (core/cpu.hpp)
  Context c;
  c.cfg = exp.config;
  c.canonical = exp.canonical;
  c.method = &method(c.cfg.method);
  c.network = c.method->network(c.cfg);
  c.seg_head = c.method->trains_seg_head(c.cfg, c.network);
  c.motion_loss = c.cfg.loss.options();
  c.grid = data::grid_of(c.cfg.data);
  c.hash = data::data_config_hash(c.cfg.data, c.cfg.data.dataset, c.cfg.data.version);
  const std::filesystem::path cache =
      cache_override.empty() ? data::default_cache_dir(c.cfg.runtime.cache_dir, c.cfg.data) : cache_override;
  c.cache = data::open_cache(cache, c.hash);
  c.threads = ThreadBudget::resolve(c.cfg.runtime.threads).total;
  const dist::Group* g = dist::current();
  c.device = resolve_device(c.cfg.runtime.device, g ? g->local_rank() : 0);
  compat::set_current_device(c.device);
  if (g && c.device.is_cuda()) spdlog::info("{}: training on {}", g->who(), c.device.str());
  // bf16 on a CPU without it in hardware is emulated by oneDNN: slower than fp32, not faster.
  static bool bf16_warned = false;
  if (c.cfg.train.precision == "bf16" && c.device.is_cpu() && !cpu_info().native_bf16() && !bf16_warned) {
    bf16_warned = true;
    // Measured with BM_TrainStep (cpu input, 1 thread): 2.1x on a Xeon with AVX-512F (2026-12-18), 17x on an
    // AMD EPYC with AVX2 only (864 ms against 14,695 ms, 2026-12-19).
    const bool avx512 = cpu_info().has("avx512f");
    spdlog::warn("train.precision: bf16 on {}, which has no bf16 in hardware (AVX512-BF16 or AMX): oneDNN emulates it, "
                 "{} slower per training step than fp32 on such a CPU (BM_TrainStep, docs/reference.md); "
                 "train.precision: fp32 is faster here",
                 cpu_info().summary(), avx512 ? "about 2x" : "about 17x");
  }
  return c;
}

void assign_annotations(Context& c, const std::vector<data::CacheEntry>& train) {
  auto headers = [&c](const data::CacheEntry& e) {
    return data::read_sample(data::CacheFile::open(e.file, c.hash, false), data::SampleParts::headers()).frames;
  };
  if (c.cfg.data.annotation_mode == "per_frame") {
    for (const auto& e : train)
      for (const auto& f : headers(e))
        if (f.present) c.annotated.insert(f.token);
    return;
  }
  // one_frame_per_sequence: chunks of 10 consecutive training samples of a scene, one seeded pick each.
  std::map<int, std::vector<const data::CacheEntry*>> by_scene;
  for (const auto& e : train) by_scene[e.scene].push_back(&e);
  for (auto& [scene, list] : by_scene) {
    std::sort(list.begin(), list.end(), [](auto* a, auto* b) { return a->k < b->k; });
    for (std::size_t i = 0; i < list.size(); i += 10) {
      const std::size_t n = std::min<std::size_t>(10, list.size() - i);
      std::mt19937_64 rng(mix(std::uint64_t(c.cfg.data.annotation_seed), mix(std::uint64_t(scene), i)));
      const std::size_t pick = i + std::uniform_int_distribution<std::size_t>(0, n - 1)(rng);
      for (std::size_t j = i; j < i + n; ++j) c.omega[list[j]->name] = j == pick ? 1.0 : 0.0;
      c.annotated.insert(headers(*list[pick])[data::kCurFrame].token);
    }
  }
}

}  // namespace motionlab::train
