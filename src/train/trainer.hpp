// Training and evaluation of a run: the run folder (lock, config, status, metrics) around the method's
// stages (src/train/method.hpp, src/train/stage.hpp), and the evaluation of a run folder by the reference
// protocol (src/train/evaluate.cpp).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "core/config/experiment.hpp"

namespace motionlab::train {

// Checks what the config layer cannot (names in torch-side registries: loss.penalty.name); InputError naming
// the key otherwise. train_run calls it before any work.
void check_experiment(const config::ResolvedExperiment& exp);

struct TrainOptions {
  bool progress = true;
  std::filesystem::path cache;  // empty: the default cache folder of the config
};

struct RunResult {
  std::string run_id, state;  // state: done | diverged
  std::filesystem::path dir;
  nlohmann::json metrics;
};

// Trains (or resumes) the run of `exp` under runtime.runs_dir/<run_id>/ and evaluates it on val and test.
// InputError before any training for an unknown method, a model the method cannot train, a missing cache
// or one of another data config, or a split without samples.
RunResult train_run(const config::ResolvedExperiment& exp, const TrainOptions& options);

// What `eval RUN_DIR --export DIR` writes: the protocol's inputs of every evaluated sample, batched, as the
// eval_*.npy files `eval metrics` reads (the golden data's names), plus eval_samples.json (run id, split,
// sample names in order) and metrics.json of the exported samples. max_samples > 0 evaluates only the first
// max_samples samples of the split (in cache order).
struct EvalExport {
  std::filesystem::path dir;  // empty: no export
  std::size_t max_samples = 0;
};

// Evaluates the final checkpoint of a run folder on `split` and returns the metrics JSON. With an export
// dir, the folder must not exist yet (or be empty); it appears whole once every sample is in.
nlohmann::json evaluate_run(const std::filesystem::path& run_dir, const std::string& split, int threads,
                            const std::filesystem::path& cache = {}, const EvalExport& exported = {});

}  // namespace motionlab::train
