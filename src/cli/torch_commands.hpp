// The commands that need LibTorch (train, eval RUN_DIR, loss eval, model ...): their options, which the
// torch-free parser fills, and their entry points. Each run_* has two definitions, one per executable:
// the real one in cmd_*_torch.cpp (motionlab-torch), and in runtime_front.cpp (the torch-free `motionlab`)
// one that runs the same command line in motionlab-torch (exec: same pid, same stdio, same exit code).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace motionlab::cli {

struct TrainCmdOptions {
  std::string config, cache;
  std::vector<std::string> overrides;
  int nproc = 1;
  int dist_timeout_s = 1800;
  std::string dist_backend = "auto";
  // `sweep run` passes the job's run id: a config file edited after the sweep planned its jobs would make
  // the child train another run into another folder (issue 42's recipe probe did); refused instead.
  std::string expect_run_id;
};
int run_train(const TrainCmdOptions& o);

struct EvalRunOptions {
  std::string run_dir, split = "test", cache, export_dir;
  int threads = 0;
  std::size_t samples = 0;
};
int run_eval_run(const EvalRunOptions& o);

struct LossEvalOptions {
  std::string loss, inputs, out;
  std::vector<std::string> overrides;
};
int run_loss_eval(const LossEvalOptions& o);

struct ModelSummaryOptions {
  std::string model, profile = "paper";
};
int run_model_summary(const ModelSummaryOptions& o);

struct ModelImportOptions {
  std::string from, model, out, profile = "paper";
};
int run_model_import(const ModelImportOptions& o);

struct ModelRunOptions {
  std::string model, weights, input, out;
  bool fold_bn = false, bf16 = false;
};
int run_model_run(const ModelRunOptions& o);

}  // namespace motionlab::cli
