// The eval export (`motionlab eval RUN --export DIR`, read by `motionlab eval metrics --inputs DIR`): the
// protocol's inputs of every evaluated sample as float32 npy arrays named as in the golden reference data,
// plus eval_samples.json (run id, split, sample names in order) and metrics.json. The file names and shapes
// are spelled here alone: the writer and the reader are these functions.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/npy.hpp"
#include "eval/metrics.hpp"

namespace motionlab::eval {

// The arrays of an export, batched over N samples (each sample's block contiguous, row-major).
struct ExportArrays {
  std::int64_t steps = -1, H = 0, W = 0;
  bool has_fgbg = true;  // false as soon as one sample has no FG/BG head
  std::vector<float> gt_disp, valid, pred, fgbg, category, non_empty;
  std::vector<std::string> names;
  // Appends one sample; InputError naming `name` when its steps or grid differ from the samples before it.
  void add(const EvalSample& s, const std::string& name);
  std::int64_t size() const { return std::int64_t(names.size()); }
};

// Writes `a` into a sibling temp folder, then renames it to `dir` (which must be absent or empty).
void write_export(const std::filesystem::path& dir, const ExportArrays& a, const nlohmann::json& metrics,
                  const std::string& run_id, const std::string& split, const EvalOptions& options = {});

// What `eval metrics` reads: one sample (steps, H, W, 2) as the golden data has it, or a batch.
struct ExportInputs {
  NpyArray gt, valid, pred, fgbg, category, non_empty;
  EvalOptions options;  // the protocol bounds of the run that wrote it (eval_samples.json "protocol"; else the defaults)
  std::int64_t N = 1, S = 0, H = 0, W = 0;
  EvalSample sample(std::int64_t n) const;  // views into the arrays
};
// fgbg_dir: where the FG/BG logits come from (the same folder, or another export of the same samples, which
// must then hold them). InputError naming the file and the field for a missing array, a wrong dtype or
// shape, or sample lists that differ.
ExportInputs read_export(const std::filesystem::path& dir, const std::filesystem::path& fgbg_dir = {});

// The protocol bounds an export was evaluated with (eval_samples.json "protocol"), the defaults without.
EvalOptions export_protocol(const std::filesystem::path& dir);

// The sample names of an export (eval_samples.json), empty when the folder has none.
std::vector<std::string> export_sample_names(const std::filesystem::path& dir);

}  // namespace motionlab::eval
