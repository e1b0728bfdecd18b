#include "train/trainer.hpp"

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include <chrono>
#include <ctime>
#include <optional>
#include <thread>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/provenance.hpp"
#include "core/threads.hpp"
#include "core/torch_compat.hpp"
#include "model/checkpoint.hpp"
#include "train/distributed.hpp"
#include "train/evaluate.hpp"
#include "train/stage.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::train {

namespace {

// One process per run folder: a second `train` of the same experiment (or `config reindex`) must not write
// into a run that is being trained.
FolderLock lock_run(const fs::path& dir) {
  long holder = 0;
  auto lock = FolderLock::try_acquire(dir, &holder);
  // A holder that is dying (a sweep's child killed with its runner) lets go within milliseconds.
  for (int i = 0; i < 50 && !lock; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    lock = FolderLock::try_acquire(dir, &holder);
  }
  if (!lock) {
    throw RuntimeFailure(dir.string() + ": being trained by another motionlab process" +
                         (holder > 0 ? " (pid " + std::to_string(holder) + ")" : std::string()) +
                         "; wait for it to end or stop it");
  }
  return std::move(*lock);
}

// The motion stage: the method's batches and loss on its network.
bool motion_stage(const Context& c, model::Network net, const RunFolder& run) {
  StageSpec st;
  st.name = "motion";
  st.epochs = c.cfg.train.epochs;
  st.batch_size = c.cfg.train.batch_size;
  st.per_epoch = c.cfg.train.samples_per_epoch;
  const auto& items = c.cache.split("train");
  st.items = items.size();
  st.make = [&c, &items](const std::vector<std::size_t>& picks, int epoch) {
    std::vector<data::CacheEntry> entries;
    for (std::size_t i : picks) entries.push_back(items[i]);
    Batch b = c.method->make_batch(c, entries, epoch);
    if (c.device.is_cuda()) b.bev = b.bev.pin_memory();  // the copy to the GPU then runs asynchronously
    return b;
  };
  st.step = [&c](model::NetworkImpl& net, Batch& b, int epoch, Terms& terms, StageTimes& t) {
    const auto f0 = std::chrono::steady_clock::now();
    const auto out = forward(c, net, b.bev);
    compat::synchronize(c.device);  // GPU phases are timed when they end
    const auto f1 = std::chrono::steady_clock::now();
    torch::Tensor total = c.method->loss(c, out, b, epoch, terms);
    if (!total.defined() && dist::current()) {
      // Nothing supervises this rank's share (MotionNet: no valid GT cell): it still takes part in the
      // step's collectives, with a zero loss.
      total = torch::zeros({}, out.offsets.defined() ? out.offsets.options() : out.disp.options());
      for (const torch::Tensor* o : {&out.disp, &out.fgbg, &out.offsets, &out.cell_class, &out.state})
        if (o->defined()) total = total + (*o * 0).sum();
    }
    compat::synchronize(c.device);
    t.forward += std::chrono::duration<double>(f1 - f0).count();
    t.loss += std::chrono::duration<double>(std::chrono::steady_clock::now() - f1).count();
    return total;
  };
  return run_stage(c, net, st, run);
}

}  // namespace

namespace {

// Rank 0's part before training: the run folder (locked for the whole run), its config, a run of other
// data set aside, or a finished run's metrics (then nothing is trained).
struct Prepared {
  std::optional<FolderLock> lock;
  bool done = false;
  json metrics;
};

Prepared prepare_folder(const config::ResolvedExperiment& exp, const Context& c, const fs::path& dir) {
  Prepared p;
  fs::create_directories(dir);
  p.lock.emplace(lock_run(dir));
  // A training killed while it wrote a file left its temp file; nobody else writes here now (the lock).
  const int stale = remove_stale_temp_files(dir) + remove_stale_temp_files(dir / "checkpoints");
  if (stale) spdlog::info("{}: removed {} temp file(s) of a killed training", dir.string(), stale);
  write_file_atomic(dir / "config.yaml", config::to_yaml(exp.full));
  write_file_atomic(dir / "config.json", json{{"run_id", exp.run_id}, {"group_id", exp.group_id}, {"canonical", exp.canonical},
                                              {"full", exp.full}}.dump(2) + "\n");
  json st;
  if (fs::exists(dir / "status.json")) {
    try {
      st = json::parse(read_file(dir / "status.json"));
    } catch (const json::exception& e) {
      // Nothing tells what the folder holds: it is set aside (kept) like a run on other data.
      spdlog::warn("{}: status.json is unreadable ({})", dir.string(), std::string(e.what()).substr(0, 80));
      st = json{{"data_hash", "?"}};
    }
  }
  if (!st.is_null()) {
    if (st.value("data_hash", std::string()) != c.hash) {
      // The dataset or its cache changed under the same config: the old run no longer describes it.
      // Keep it (renamed), start afresh.
      const fs::path aside = dir.string() + ".stale-" + std::to_string(std::time(nullptr));
      spdlog::warn("{}: trained on other data (hash {} vs {}); moved to {}", dir.string(),
                   st.value("data_hash", "").substr(0, 12), c.hash.substr(0, 12), aside.string());
      fs::rename(dir, aside);
      fs::create_directories(dir);
      p.lock.emplace(lock_run(dir));  // the old lock moved with the old folder
      write_file_atomic(dir / "config.yaml", config::to_yaml(exp.full));
    } else if (st.value("state", "") == "done" && fs::exists(dir / "metrics.json")) {
      try {
        p.metrics = json::parse(read_file(dir / "metrics.json"));
        spdlog::info("{}: already done", dir.string());
        p.done = true;
        return p;
      } catch (const json::exception& e) {
        // Cut or damaged: the stages resume from their last checkpoints (no epoch left) and evaluate again.
        spdlog::warn("{}: metrics.json is unreadable ({}); evaluating the run again", dir.string(),
                     std::string(e.what()).substr(0, 80));
      }
    }
  }
  write_status(dir, {{"state", "running"}, {"data_hash", c.hash}, {"started", provenance().to_json()}});
  // A dirty build: the change it was built from, beside the results it produces.
  if (const std::string diff = git_diff(); !diff.empty()) write_file_atomic(dir / "code.diff", diff);
  return p;
}

// Test hook: MOTIONLAB_TEST_DUMP_WEIGHTS=DIR writes each rank's trained parameters and BatchNorm
// statistics, in state order, as raw float32 to DIR/rank<r>.f32 (for the data-parallel tests).
void dump_weights(model::NetworkImpl& net, int rank) {
  const char* d = std::getenv("MOTIONLAB_TEST_DUMP_WEIGHTS");
  if (!d) return;
  std::vector<torch::Tensor> flat;
  for (const auto& [name, t] : model::state_dict(net))
    if (t.is_floating_point()) flat.push_back(t.detach().reshape({-1}).to(torch::kFloat32));
  const torch::Tensor all = torch::cat(flat).contiguous();
  fs::create_directories(d);
  write_file_atomic(fs::path(d) / ("rank" + std::to_string(rank) + ".f32"),
                    std::string(static_cast<const char*>(all.data_ptr()), std::size_t(all.numel()) * sizeof(float)));
}

}  // namespace

RunResult train_run(const config::ResolvedExperiment& exp, const TrainOptions& opt) {
  Context c = make_context(exp, opt.cache);
  const auto& train_items = c.cache.split("train");
  (void)c.cache.split("val");
  (void)c.cache.split("test");
  ThreadBudget{c.threads}.apply_to_torch();
  dist::Group* g = dist::current();
  const bool lead = !g || g->rank() == 0;

  RunResult res;
  res.run_id = exp.run_id;
  res.dir = fs::path(c.cfg.runtime.runs_dir) / exp.run_id;
  Prepared prep;
  if (g) {
    // Every rank must train on the same samples: the cache's data hash agrees.
    const auto [lo, hi] = dist::range_across(*g, {double(std::stoull(c.hash.substr(0, 12), nullptr, 16))});
    if (lo != hi)
      throw InputError(g->who() + ": the ranks read caches of different data (this rank's hash " + c.hash.substr(0, 12) +
                       "); give every rank the same cache");
  }
  if (lead) prep = prepare_folder(exp, c, res.dir);
  if (g) {  // the others wait for rank 0's folder, and learn whether the run is already done
    std::vector<torch::Tensor> flag{torch::tensor({prep.done ? 1.0 : 0.0}, torch::kFloat64)};
    g->broadcast(flag);
    prep.done = flag[0].item<double>() > 0;
  }
  if (prep.done) {
    res.metrics = prep.metrics;
    res.state = "done";
    return res;
  }
  assign_annotations(c, train_items);
  const auto t0 = std::chrono::steady_clock::now();
  json summary = json::object();
  const RunFolder run{res.dir, opt.progress && lead, lead ? &summary : nullptr};

  if (!c.method->before_motion(c, run)) {
    res.state = "diverged";
    return res;
  }
  torch::manual_seed(std::uint64_t(c.cfg.seed));
  auto net = model::make_network(c.network, model_options(c, false));
  net->to(c.device);
  if (!motion_stage(c, net, run)) {
    res.state = "diverged";
    return res;
  }
  dump_weights(*net, g ? g->rank() : 0);
  res.state = "done";
  if (!lead) return res;  // rank 0 evaluates and writes the metrics
  model::save_checkpoint(res.dir / "checkpoints" / "final.pt", *net, {{"run_id", exp.run_id}});

  json figure;
  json metrics = evaluate(c, *net, c.cache.split("test"), &figure);
  if (!figure.is_null()) write_file_atomic(res.dir / "bev_figure.json", figure.dump() + "\n");
  metrics["split"] = "test";
  metrics["val"] = evaluate(c, *net, c.cache.split("val"));
  metrics["run_id"] = exp.run_id;
  metrics["data_hash"] = c.hash;
  metrics["method"] = c.cfg.method;
  metrics["training"] = summary;
  if (g) metrics["training"]["ranks"] = g->world();
  metrics["train_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_file_atomic(res.dir / "metrics.json", metrics.dump(2) + "\n");
  write_status(res.dir, {{"state", "done"}, {"data_hash", c.hash}, {"provenance", provenance().to_json()}});
  res.metrics = metrics;
  return res;
}

}  // namespace motionlab::train
