#include "train/evaluate.hpp"

#include <torch/torch.h>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/threads.hpp"
#include "eval/figure.hpp"
#include "eval/metrics.hpp"
#include "model/checkpoint.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::train {

eval::EvalOptions eval_options(const config::ExperimentConfig& cfg) {
  eval::EvalOptions o;
  o.static_threshold = cfg.eval.static_threshold;
  o.fast_to = cfg.eval.fast_to;
  return o;
}

json evaluate(const Context& c, model::NetworkImpl& net, const std::vector<data::CacheEntry>& entries, json* figure,
              eval::ExportArrays* exported) {
  net.eval();
  torch::NoGradGuard ng;
  eval::Evaluator ev(eval_options(c.cfg));
  const std::int64_t H = c.grid.size_x(), W = c.grid.size_y();
  std::size_t best_moving = 0;
  for (const auto& e : entries) {
    const Sample s = load_sample(c, e, true);
    auto out = c.method->eval_output(c, forward(c, net, s.bev.unsqueeze(0)), 0);
    out.disp = out.disp.to(torch::kCPU).contiguous();  // the evaluator reads host memory
    if (out.fgbg.defined()) out.fgbg = out.fgbg.to(torch::kCPU).contiguous();
    eval::EvalSample es;
    es.steps = s.gt.steps, es.H = int(H), es.W = int(W);
    es.gt_disp = s.gt.disp.data(), es.valid = s.gt.valid.data(), es.pred = out.disp.data_ptr<float>();
    es.category = s.gt.category.data(), es.non_empty = s.gt.non_empty.data();
    if (out.fgbg.defined()) es.fgbg = out.fgbg.data_ptr<float>();
    es.scene = e.scene;
    ev.add(es);
    if (exported) exported->add(es, e.name);
    if (figure) {
      const std::size_t moving = eval::moving_cells(es);
      if (figure->is_null() || moving > best_moving) {
        best_moving = moving;
        *figure = eval::bev_figure_data(es, e.name, c.grid.voxel[0], c.grid.x_range[0], c.grid.y_range[0]);
        (*figure)["method"] = c.cfg.method;
      }
    }
  }
  json m = ev.result().to_json();
  m["samples"] = entries.size();
  return m;
}

json evaluate_run(const fs::path& run_dir, const std::string& split, int threads, const fs::path& cache,
                  const EvalExport& exported) {
  const fs::path cfg_file = run_dir / "config.yaml";
  if (!fs::exists(cfg_file)) throw InputError(run_dir.string() + ": not a run folder (no config.yaml)");
  if (!exported.dir.empty() && fs::exists(exported.dir) &&
      (!fs::is_directory(exported.dir) || !fs::is_empty(exported.dir)))
    throw InputError(exported.dir.string() + ": --export folder exists and is not empty (nothing was overwritten)");
  const auto exp = config::resolve_experiment(cfg_file, {});
  Context c = make_context(exp, cache);
  if (threads > 0) c.threads = threads;
  ThreadBudget{c.threads}.apply_to_torch();
  const fs::path final_ckpt = run_dir / "checkpoints" / "final.pt";
  if (!fs::exists(final_ckpt)) throw InputError(run_dir.string() + ": no final checkpoint (training not finished)");
  auto loaded = model::load_checkpoint(final_ckpt, c.network);
  loaded.net->to(c.device);
  json figure;
  std::vector<data::CacheEntry> entries = c.cache.split(split);
  const bool subset = exported.max_samples > 0 && exported.max_samples < entries.size();
  if (subset) entries.resize(exported.max_samples);
  eval::ExportArrays arrays;
  json m = evaluate(c, *loaded.net, entries, subset ? nullptr : &figure, exported.dir.empty() ? nullptr : &arrays);
  if (!figure.is_null() && split == "test") write_file_atomic(run_dir / "bev_figure.json", figure.dump() + "\n");
  m["split"] = split;
  if (subset) m["subset_of_split"] = true;
  if (!exported.dir.empty()) eval::write_export(exported.dir, arrays, m, exp.run_id, split, eval_options(exp.config));
  return m;
}

}  // namespace motionlab::train
