// Training of a run: the run folder (lock, config, status, metrics) around the method's stages
// (src/train/method.hpp, src/train/stage.hpp); a run folder's evaluation is src/train/evaluate.hpp.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "config/experiment.hpp"

namespace motionlab::train {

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

}  // namespace motionlab::train
