// `motionlab eval metrics`: scores predictions stored as npy files (named as in the golden reference data)
// by the reference protocol, so that any tool's output can be compared on the same footing.
// `motionlab eval RUN_DIR` (evaluating a trained run) is in cmd_train.cpp with the trainer.
#include <CLI/CLI.hpp>
#include <iostream>

#include "cli/cli.hpp"
#include "core/error.hpp"
#include "core/fs.hpp"
#include "eval/export.hpp"
#include <nlohmann/json.hpp>

namespace motionlab::cli {

namespace {

struct EvalMetricsOptions {
  std::string inputs, out, fgbg_from;
};

int run_eval_metrics(const EvalMetricsOptions& o) {
  check_output_file(o.out, "--out");
  // --fgbg-from: another export's FG/BG head zeroes this one's motion (the same samples, in the same order).
  const eval::ExportInputs in = eval::read_export(o.inputs, o.fgbg_from);
  eval::Evaluator ev(in.options);  // the bounds of the run that exported it (a Waymo run: 0.02 m, [5, 40))
  for (std::int64_t n = 0; n < in.N; ++n) ev.add(in.sample(n));
  auto m = ev.result().to_json();
  if (!o.fgbg_from.empty()) m["fgbg_from"] = o.fgbg_from;
  write_file_atomic(o.out, m.dump(2) + "\n");
  std::cout << m.dump(2) << "\n";
  return 0;
}

}  // namespace

void add_eval_command(CLI::App& app, Action& action) {
  auto* eval = app.add_subcommand("eval", "Evaluate a run folder, or npy predictions (metrics), by the reference protocol");
  eval->require_subcommand(0, 1);
  add_eval_run_options(*eval, action);
  auto o = std::make_shared<EvalMetricsOptions>();
  auto* m = eval->add_subcommand("metrics", "Score npy predictions (eval_*.npy, as in the golden data) by the protocol");
  m->add_option("--inputs", o->inputs, "Folder with eval_gt_disp, eval_valid, eval_pred_disp_0p5s[, eval_fgbg_logits, eval_cat_map, eval_non_empty].npy")->required();
  m->add_option("--out", o->out, "metrics.json to write")->required();
  m->add_option("--fgbg-from", o->fgbg_from,
                "Folder whose eval_fgbg_logits.npy zeroes the background instead (another export of the same samples): "
                "one method's motion under another's FG/BG head");
  m->callback([&action, o] { action = [o] { return run_eval_metrics(*o); }; });
}

}  // namespace motionlab::cli
