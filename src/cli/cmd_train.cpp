// `motionlab train CONFIG.yaml [key=value ...]`: trains (or resumes) the run and evaluates it on val and
// test; `motionlab eval RUN_DIR [--split S]` re-evaluates a finished run. The parsers (torch-free); the
// commands are in cmd_train_torch.cpp.
#include <CLI/CLI.hpp>

#include "cli/cli.hpp"
#include "cli/torch_commands.hpp"
#include "cli/validators.hpp"

namespace motionlab::cli {

void add_train_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<TrainCmdOptions>();
  auto* t = app.add_subcommand("train", "Train one experiment (resumes a killed run) and evaluate it");
  t->add_option("config", o->config, "Experiment config (YAML)")->required();
  t->add_option("overrides", o->overrides, "key=value overrides");
  t->add_option("--cache", o->cache, "Sample cache folder (default: derived from the data config)");
  t->add_option("--expect-run-id", o->expect_run_id,
                "Refuse to train unless the config resolves to this run id (a prefix will do; `sweep run` passes each job's)");
  t->add_option("--nproc", o->nproc,
                "Data-parallel ranks on this machine (each takes train.batch_size / N samples of every batch "
                "and --threads / N cores). Under srun or torchrun, one rank per process comes from the environment")
      ->check(integer_in(1, 256))
      ->capture_default_str();
  t->add_option("--dist-timeout", o->dist_timeout_s,
                "Data-parallel: seconds to wait for the other ranks at the rendezvous and at every collective")
      ->check(integer_in(1, 86400))
      ->capture_default_str();
  t->add_option("--dist-backend", o->dist_backend,
                "Data-parallel collectives: auto (NCCL for GPU tensors where this build has it, Gloo for the rest), "
                "gloo (all through Gloo; ranks that share a GPU need it), nccl")
      ->check(CLI::IsMember({"auto", "gloo", "nccl"}))
      ->capture_default_str();
  t->callback([&action, o] { action = [o] { return run_train(*o); }; });
}

void add_eval_run_options(CLI::App& eval, Action& action) {
  auto o = std::make_shared<EvalRunOptions>();
  eval.add_option("run_dir", o->run_dir, "Run folder (results/runs/<run_id>)");
  eval.add_option("--split", o->split, "Split to evaluate")->capture_default_str();
  eval.add_option("--cache", o->cache, "Sample cache folder (default: derived from the run's config)");
  eval.add_option("--threads", o->threads, "Threads (0 = the run's)")->check(integer_in(0, 4096))->capture_default_str();
  eval.add_option("--export", o->export_dir,
                  "Also write the protocol's inputs (eval_*.npy, batched, as `eval metrics` reads them) and "
                  "eval_samples.json to this new folder");
  eval.add_option("--samples", o->samples, "With --export: only the first N samples of the split")->check(integer_in(0, 1e9));
  eval.callback([&action, o, &eval] {
    if (eval.get_subcommands().empty()) {
      if (o->run_dir.empty()) throw CLI::RequiredError("RUN_DIR (or the metrics subcommand)");
      action = [o] { return run_eval_run(*o); };
    }
  });
}

}  // namespace motionlab::cli
