// Evaluation of a trained motion network by the reference protocol on a split of the cache, with the BEV
// figure data of the sample with the most moving cells and, on request, the protocol's inputs for export.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/export.hpp"
#include "train/method.hpp"

namespace motionlab::train {

// The evaluator's options of an experiment (its eval.* keys).
eval::EvalOptions eval_options(const config::ExperimentConfig& cfg);

// Metrics JSON of `entries` (plus "samples"); `figure` gets the BEV figure data, `exported` every
// sample's arrays (in entry order).
nlohmann::json evaluate(const Context& c, model::NetworkImpl& net, const std::vector<data::CacheEntry>& entries,
                        nlohmann::json* figure = nullptr, eval::ExportArrays* exported = nullptr);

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
