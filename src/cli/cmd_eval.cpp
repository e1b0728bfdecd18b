// `motionlab eval metrics`: scores predictions stored as npy files (named as in the golden reference data)
// by the reference protocol, so that any tool's output can be compared on the same footing.
// `motionlab eval RUN_DIR` (evaluating a trained run) is in cmd_train.cpp with the trainer.
#include <CLI/CLI.hpp>
#include <iostream>

#include "cli/cli.hpp"
#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/npy.hpp"
#include "eval/metrics.hpp"
#include <nlohmann/json.hpp>

namespace motionlab::cli {

namespace {

struct EvalMetricsOptions {
  std::string inputs, out, fgbg_from;
};

NpyArray load_f32(const std::filesystem::path& dir, const std::string& name, bool required) {
  const auto p = dir / (name + ".npy");
  if (!std::filesystem::exists(p)) {
    if (required) throw InputError(p.string() + ": missing input");
    return {};
  }
  NpyArray a = read_npy(p);
  if (a.dtype != DType::kFloat32) throw InputError(p.string() + ": expected float32");
  return a;
}

// The sample names of an export (eval_samples.json), empty when the folder has none.
std::vector<std::string> sample_names(const std::filesystem::path& dir) {
  const auto p = dir / "eval_samples.json";
  if (!std::filesystem::exists(p)) return {};
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(p));
  } catch (const std::exception& e) {
    throw InputError(p.string() + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.contains("samples") || !j["samples"].is_array()) throw InputError(p.string() + ": field 'samples' missing or not a list");
  std::vector<std::string> names;
  for (const auto& v : j["samples"]) {
    if (!v.is_string()) throw InputError(p.string() + ": field 'samples' holds a non-string");
    names.push_back(v.get<std::string>());
  }
  return names;
}

int run_eval_metrics(const EvalMetricsOptions& o) {
  const std::filesystem::path dir(o.inputs);
  // --fgbg-from: another export's FG/BG head zeroes this one's motion (the same samples, in the same order).
  const std::filesystem::path head_dir = o.fgbg_from.empty() ? dir : std::filesystem::path(o.fgbg_from);
  if (!o.fgbg_from.empty()) {
    const auto a = sample_names(dir), b = sample_names(head_dir);
    if (!a.empty() && !b.empty() && a != b) {
      throw InputError((head_dir / "eval_samples.json").string() + ": field 'samples' differs from " +
                       (dir / "eval_samples.json").string() + " (the FG/BG logits must be of the same samples, in order)");
    }
  }
  const NpyArray gt = load_f32(dir, "eval_gt_disp", true), valid = load_f32(dir, "eval_valid", true),
                 pred = load_f32(dir, "eval_pred_disp_0p5s", true),
                 fgbg = load_f32(head_dir, "eval_fgbg_logits", !o.fgbg_from.empty()),
                 cat = load_f32(dir, "eval_cat_map", false), ne = load_f32(dir, "eval_non_empty", false);
  // One sample (steps, H, W, 2) or a batch (N, steps, H, W, 2).
  const bool batched = gt.shape.size() == 5;
  if (gt.shape.size() != 4 && !batched) throw InputError((dir / "eval_gt_disp.npy").string() + ": expected (steps, H, W, 2) or (N, steps, H, W, 2), got " + shape_string(gt.shape));
  const std::int64_t N = batched ? gt.shape[0] : 1, S = gt.shape[batched ? 1 : 0], H = gt.shape[batched ? 2 : 1],
                     W = gt.shape[batched ? 3 : 2];
  auto expect = [&](const NpyArray& a, const std::string& name, std::vector<std::int64_t> shape) {
    if (a.data.empty()) return;
    if (batched) shape.insert(shape.begin(), N);
    if (a.shape != shape) {
      throw InputError((dir / (name + ".npy")).string() + ": shape " + shape_string(a.shape) + ", expected " + shape_string(shape));
    }
  };
  expect(valid, "eval_valid", {S, H, W});
  expect(pred, "eval_pred_disp_0p5s", {2, H, W});
  if (!fgbg.data.empty()) {
    std::vector<std::int64_t> shape{2, H, W};
    if (batched) shape.insert(shape.begin(), N);
    if (fgbg.shape != shape) {
      throw InputError((head_dir / "eval_fgbg_logits.npy").string() + ": shape " + shape_string(fgbg.shape) +
                       ", expected " + shape_string(shape) + (o.fgbg_from.empty() ? "" : " (those of --inputs)"));
    }
  }
  expect(cat, "eval_cat_map", {H, W, 5});
  expect(ne, "eval_non_empty", {H, W});
  if (!fgbg.data.empty() && (cat.data.empty() || ne.data.empty())) {
    throw InputError(dir.string() + ": FG/BG logits given without eval_cat_map.npy and eval_non_empty.npy");
  }
  eval::Evaluator ev;
  const std::size_t hw = std::size_t(H * W);
  for (std::int64_t n = 0; n < N; ++n) {
    eval::EvalSample s;
    s.steps = int(S), s.H = int(H), s.W = int(W);
    s.gt_disp = gt.as<float>() + std::size_t(n) * std::size_t(S) * hw * 2;
    s.valid = valid.as<float>() + std::size_t(n) * std::size_t(S) * hw;
    s.pred = pred.as<float>() + std::size_t(n) * 2 * hw;
    // The category map also serves a model without a FG/BG head (the GT-zeroing diagnostic, static split).
    if (!fgbg.data.empty()) s.fgbg = fgbg.as<float>() + std::size_t(n) * 2 * hw;
    if (!cat.data.empty()) s.category = cat.as<float>() + std::size_t(n) * hw * 5;
    if (!ne.data.empty()) s.non_empty = ne.as<float>() + std::size_t(n) * hw;
    ev.add(s);
  }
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
