// One training stage (PreSegNet or the motion network): Adam with the step schedule, the epoch's seeded
// draw, a prefetching loader, the NaN guard, per-epoch checkpoints with automatic resume, model selection
// over the last epochs, and the JSONL log.
#pragma once

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "train/method.hpp"

namespace motionlab::train {

struct StageTimes {
  double data = 0, forward = 0, loss = 0, backward = 0, step = 0;
  double sync = 0;  // data-parallel: summing the gradients across the ranks
  nlohmann::json to_json() const;
};

struct StageSpec {
  std::string name;  // "presegnet" | "motion": checkpoint names and the train.jsonl "stage" field
  int epochs = 1, batch_size = 1;
  int per_epoch = 0;     // items drawn per epoch (a fresh subset each epoch); 0 = all
  int order_salt = 0;    // added to the epoch in the seed of the draw (PreSegNet: 1000000)
  std::size_t items = 0;  // what an epoch draws from; make gets indices into the stage's own item list
  std::function<Batch(const std::vector<std::size_t>& items, int epoch)> make;
  // The loss of a batch after forward (undefined: skip the batch); timings of forward and loss go to t.
  std::function<torch::Tensor(model::NetworkImpl&, Batch&, int epoch, Terms&, StageTimes& t)> step;
  // Model selection (spec Q23): a validation score computed after each of the last `select_last` epochs;
  // the best epoch's weights (<stage>_best.pt) end the stage instead of the last ones.
  std::function<double(model::NetworkImpl&)> select;
  int select_last = 0;
};

// Trains `net` through the stage in run.dir (resuming from its last checkpoint); false when the loss
// diverged (status.json then says where).
// Data-parallel (dist::current() set): every rank runs this with the same spec. Each batch of the epoch's
// draw (a function of seed and epoch, as in one process) is split into contiguous shares, one per rank;
// each rank's loss is scaled by its share of the batch, the gradients summed, BatchNorm synchronised, so
// that a step is the one-process step on the whole batch (up to float summation order). Rank 0 alone
// writes checkpoints, train.jsonl and status.json and runs the model selection; every rank ends with its
// weights. `step` must return a loss with a graph there (no skipped batches).
bool run_stage(const Context& c, model::Network net, const StageSpec& st, const RunFolder& run);

// A motion stage at zero motion: from epoch penalty_warmup_epochs + 3 on, the mean predicted 0.5 s motion of
// the supervised points (train.jsonl's `motion_length`) below kZeroMotionLength, under a third of the protocol's
// 0.2 m-per-second zeroing rule. Such a run scores as the zero predictor (docs/old-data/findings-40-scenes.md: a bounded
// penalty from this start). The warning for the log, naming the cure where there is one; empty otherwise.
// Measured (gm_start's plain GM, cpu profile): a seed that ends at zero motion has 0.019 / 0.016 at epochs
// 2 / 3, a seed that moves 0.074 / 0.66.
constexpr double kZeroMotionLength = 0.03;  // m per 0.5 s
std::string zero_motion_warning(const loss::MotionLossOptions& loss, int epoch, const Terms& epoch_terms);

// Writes status.json of a run folder atomically.
void write_status(const std::filesystem::path& dir, const nlohmann::json& status);

// Appends one JSON line to a log (train.jsonl); RuntimeFailure naming the file when the write fails.
void append_line(const std::filesystem::path& log, const nlohmann::json& line);

// Drops the lines of `stage` from epoch `start` on (and lines cut by a kill) from a train.jsonl: epochs
// logged by a killed attempt after its last checkpoint are redone.
void drop_lines_from(const std::filesystem::path& log, const std::string& stage, int start);

// Copies the weights (parameters and buffers) of `from` into `to`.
void copy_weights(model::NetworkImpl& from, model::NetworkImpl& to);

}  // namespace motionlab::train
