// `motionlab train CONFIG.yaml [key=value ...]`: trains (or resumes) the run and evaluates it on val and
// test; `motionlab eval RUN_DIR [--split S]` re-evaluates a finished run.
#include <CLI/CLI.hpp>
#include <iostream>

#include "cli/cli.hpp"
#include "core/config/experiment.hpp"
#include "core/error.hpp"
#include "core/fs.hpp"
#include "train/trainer.hpp"

namespace motionlab::cli {

namespace {

struct TrainCmdOptions {
  std::string config, cache;
  std::vector<std::string> overrides;
};

void print_metrics(const nlohmann::json& m) {
  for (const char* g : {"static", "slow", "fast"}) {
    if (!m.contains(g)) continue;
    std::printf("  %-6s n=%-7lld mean %.4f  median %.4f\n", g, (long long)m[g]["count"].get<std::int64_t>(),
                m[g]["mean"].get<double>(), m[g]["median"].get<double>());
  }
  if (m.contains("static_sources")) {
    const auto& src = m["static_sources"];
    std::printf("  static error from background cells %.4f (%.2f%% moved), from still objects %.4f (%lld cells, %.1f%% moved)\n",
                src["bg"]["share_of_static_mean"].get<double>(), 100 * src["bg"]["moved_fraction"].get<double>(),
                src["fg"]["share_of_static_mean"].get<double>(), (long long)src["fg"]["count"].get<std::int64_t>(),
                100 * src["fg"]["moved_fraction"].get<double>());
    if (src.contains("bg_near_moving"))
      std::printf("  of the background's: %.4f from the %lld cells within %d cells of a moving one (%.1f%% moved)\n",
                  src["bg_near_moving"]["share_of_static_mean"].get<double>(),
                  (long long)src["bg_near_moving"]["count"].get<std::int64_t>(),
                  src["bg_near_moving"].value("within_cells", 0), 100 * src["bg_near_moving"]["moved_fraction"].get<double>());
  }
  if (m.contains("diagnostics")) {
    const auto& d = m["diagnostics"];
    auto line = [&](const char* key, const char* what) {
      if (!d.contains(key)) return;
      std::printf("  %s: static %.4f  slow %.4f  fast %.4f\n", what, d[key]["static"].get<double>(),
                  d[key]["slow"].get<double>(), d[key]["fast"].get<double>());
    };
    line("oracle_fgbg", "diagnostic, BG zeroed by the GT categories");
    line("no_zeroing", "diagnostic, no BG zeroing (the motion head alone)");
  }
  if (m.contains("bg_acc")) {
    std::printf("  FG/BG accuracy: BG %.1f%%  FG %.1f%%  overall %.1f%%\n", 100 * m["bg_acc"].get<double>(),
                100 * m["fg_acc"].get<double>(), 100 * m["overall_acc"].get<double>());
  }
}

int run_train(const TrainCmdOptions& o) {
  const auto exp = config::resolve_experiment(o.config, o.overrides);
  try {
    train::check_experiment(exp);
  } catch (const InputError& e) {
    throw InputError(o.config + ": " + e.what());
  }
  train::TrainOptions t;
  t.cache = o.cache;
  const auto r = train::train_run(exp, t);
  if (r.state != "done") {
    std::cerr << r.dir.string() << ": run " << r.state << " (see status.json)\n";
    return int(ExitCode::kDiverged);
  }
  std::printf("%s: done\ntest:\n", r.dir.string().c_str());
  print_metrics(r.metrics);
  if (r.metrics.contains("val")) {
    std::printf("val:\n");
    print_metrics(r.metrics["val"]);
  }
  return 0;
}

struct EvalRunOptions {
  std::string run_dir, split = "test", cache, export_dir;
  int threads = 0;
  std::size_t samples = 0;
};

int run_eval_run(const EvalRunOptions& o) {
  if (o.samples > 0 && o.export_dir.empty()) throw InputError("--samples: only with --export (a run's metrics cover its whole split)");
  train::EvalExport ex;
  ex.dir = o.export_dir;
  ex.max_samples = o.samples;
  const auto m = train::evaluate_run(o.run_dir, o.split, o.threads, o.cache, ex);
  if (m.value("subset_of_split", false)) {  // a subset: the run's metrics.json stays as it is
    std::printf("%s (%s, first %zu samples; exported to %s; the run's metrics.json is unchanged):\n", o.run_dir.c_str(),
                o.split.c_str(), o.samples, o.export_dir.c_str());
    print_metrics(m);
    return 0;
  }
  // The run's metrics.json keeps what training wrote (the other split, timings, provenance): the test
  // metrics sit at the top level, every other split under its name.
  const auto file = std::filesystem::path(o.run_dir) / "metrics.json";
  nlohmann::json out = m;
  if (std::filesystem::exists(file)) {
    try {
      out = nlohmann::json::parse(read_file(file));
      if (o.split == "test") {
        for (const auto& [k, v] : m.items()) out[k] = v;
      } else {
        nlohmann::json sub = m;
        sub.erase("split");
        out[o.split] = sub;
      }
    } catch (const nlohmann::json::exception&) {
      out = m;  // an unreadable file is replaced
    }
  }
  write_file_atomic(file, out.dump(2) + "\n");
  std::printf("%s (%s)%s%s:\n", o.run_dir.c_str(), o.split.c_str(), o.export_dir.empty() ? "" : ", exported to ",
              o.export_dir.c_str());
  print_metrics(m);
  return 0;
}

}  // namespace

void add_train_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<TrainCmdOptions>();
  auto* t = app.add_subcommand("train", "Train one experiment (resumes a killed run) and evaluate it");
  t->add_option("config", o->config, "Experiment config (YAML)")->required();
  t->add_option("overrides", o->overrides, "key=value overrides");
  t->add_option("--cache", o->cache, "Sample cache folder (default: derived from the data config)");
  t->callback([&action, o] { action = [o] { return run_train(*o); }; });
}

void add_eval_run_options(CLI::App& eval, Action& action) {
  auto o = std::make_shared<EvalRunOptions>();
  eval.add_option("run_dir", o->run_dir, "Run folder (results/runs/<run_id>)");
  eval.add_option("--split", o->split, "Split to evaluate")->capture_default_str();
  eval.add_option("--cache", o->cache, "Sample cache folder (default: derived from the run's config)");
  eval.add_option("--threads", o->threads, "Threads (0 = the run's)")->capture_default_str();
  eval.add_option("--export", o->export_dir,
                  "Also write the protocol's inputs (eval_*.npy, batched, as `eval metrics` reads them) and "
                  "eval_samples.json to this new folder");
  eval.add_option("--samples", o->samples, "With --export: only the first N samples of the split");
  eval.callback([&action, o, &eval] {
    if (eval.get_subcommands().empty()) {
      if (o->run_dir.empty()) throw CLI::RequiredError("RUN_DIR (or the metrics subcommand)");
      action = [o] { return run_eval_run(*o); };
    }
  });
}

}  // namespace motionlab::cli
