// `motionlab train` and `motionlab eval RUN_DIR`: the commands themselves (motionlab-torch); their parsers
// are in cmd_train.cpp.
#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdlib>
#include <iostream>

#include "cli/cli.hpp"
#include "cli/torch_commands.hpp"
#include "core/signals.hpp"
#include "config/experiment.hpp"
#include "core/error.hpp"
#include "cli/launch.hpp"
#include "core/fs.hpp"
#include "core/threads.hpp"
#include "train/context.hpp"
#include "train/distributed.hpp"
#include "train/evaluate.hpp"
#include "train/trainer.hpp"

namespace motionlab::cli {

namespace {

// The child command of `train --nproc N`: this command line without --nproc, with --threads set to the
// rank's share of the cores.
std::vector<std::string> rank_command(int threads_per_rank) {
  std::vector<char> exe(4096);
  const ssize_t n = ::readlink("/proc/self/exe", exe.data(), exe.size() - 1);
  if (n <= 0) throw RuntimeFailure("train --nproc: cannot find this executable (/proc/self/exe)");
  const auto& in = command_line();
  std::vector<std::string> out{std::string(exe.data(), std::size_t(n)), "--threads", std::to_string(threads_per_rank)};
  for (std::size_t i = 1; i < in.size(); ++i) {
    const std::string& a = in[i];
    if (a == "--nproc" || a == "--threads") {
      ++i;
      continue;
    }
    if (a.rfind("--nproc=", 0) == 0 || a.rfind("--threads=", 0) == 0) continue;
    out.push_back(a);
  }
  return out;
}

void print_metrics(const nlohmann::json& m) {
  for (const char* g : {"static", "slow", "fast", "static_far"}) {
    if (!m.contains(g)) continue;
    std::printf("  %-10s n=%-7lld mean %.4f  median %.4f\n", g, (long long)m[g]["count"].get<std::int64_t>(),
                m[g]["mean"].get<double>(), m[g]["median"].get<double>());
  }
  if (m.contains("eval_noise")) {
    const auto& n = m["eval_noise"];
    std::printf("  evaluation noise (bootstrap over %lld scenes, relative sd): static %.1f%%, slow %.1f%%, fast %.1f%%, "
                "static_far %.1f%%\n",
                (long long)n.value("scenes", 0), 100 * n.value("static", 0.0), 100 * n.value("slow", 0.0),
                100 * n.value("fast", 0.0), 100 * n.value("static_far", 0.0));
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

}  // namespace

int run_train(const TrainCmdOptions& o) {
  install_stop_handlers();  // SIGTERM / SIGINT: stop at the next safe point (docs/reliability.md, Signals)
  const auto exp = config::resolve_experiment(o.config, o.overrides);
  if (!o.expect_run_id.empty() && exp.run_id.rfind(o.expect_run_id, 0) != 0)
    throw InputError(o.config + ": resolves to run " + exp.run_id.substr(0, 12) + ", not the expected " +
                     o.expect_run_id.substr(0, 12) + " (--expect-run-id): a config file it reads changed after the sweep "
                     "planned its jobs; run `sweep run` again to plan from the files as they are");
  try {
    train::check_experiment(exp);
  } catch (const InputError& e) {
    throw InputError(o.config + ": " + e.what());
  }
  namespace dist = train::dist;
  const dist::Env env = dist::env_from_environment();
  const dist::Backend want = o.dist_backend == "nccl"   ? dist::Backend::kNccl
                             : o.dist_backend == "gloo" ? dist::Backend::kGloo
                                                        : dist::Backend::kAuto;
  if (o.nproc > 1 || env.world > 1) dist::check_backend(want);
  if (o.nproc > 1) {
    if (env.world > 1)
      throw InputError("--nproc: this process already is rank " + std::to_string(env.rank) + " of " + std::to_string(env.world) +
                       " (" + env.source + " in the environment); drop --nproc");
    const int threads = ThreadBudget::resolve(exp.config.runtime.threads).total;
    return launch_ranks(o.nproc, rank_command(std::max(1, threads / o.nproc)), o.dist_timeout_s + 5);
  }
  std::unique_ptr<dist::Group> group;
  if (env.world > 1) {
    const torch::Device dev = train::resolve_device(exp.config.runtime.device, env.local_rank);
    group = dist::Group::connect(env, std::chrono::seconds(o.dist_timeout_s), want, dev.is_cuda() ? int(dev.index()) : -1);
    if (env.rank == 0) spdlog::info("{} ranks, collectives over {}", env.world, group->backend());
    if (env.rank != 0 && spdlog::get_level() < spdlog::level::warn) spdlog::set_level(spdlog::level::warn);
  }
  struct Current {
    explicit Current(dist::Group* g) { dist::set_current(g); }
    ~Current() { dist::set_current(nullptr); }
  } current(group.get());
  train::TrainOptions t;
  t.cache = o.cache;
  train::RunResult r;
  try {
    r = train::train_run(exp, t);
  } catch (const dist::PeerLost& e) {
    // Under `train --nproc` the launcher names the rank that stopped; alone, say what this rank saw.
    if (!std::getenv("MOTIONLAB_LAUNCHED")) throw;
    return int(ExitCode::kRuntime);
  }
  if (group && group->rank() != 0) return r.state == "done" ? 0 : int(ExitCode::kDiverged);  // rank 0 reports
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

}  // namespace motionlab::cli
