// `motionlab sweep plan|run|status SWEEP.yaml`, `motionlab report` and `motionlab demo` (synthetic data
// -> prepare -> the demo sweep -> its report: the README's main command).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>
#include <iostream>

#include "cli/cli.hpp"
#include "core/signals.hpp"
#include "cli/validators.hpp"
#include "config/experiment.hpp"
#include "core/error.hpp"
#include "core/resources.hpp"
#include "core/strings.hpp"
#include "data/prepare.hpp"
#include "data/synth/synth.hpp"
#include "report/claims.hpp"
#include "report/compare.hpp"
#include "report/report.hpp"
#include "sweep/runner.hpp"

namespace fs = std::filesystem;

namespace motionlab::cli {

namespace {

int run_sweep_run(const sweep::RunnerOptions& o) {
  install_stop_handlers();  // SIGTERM / SIGINT: stop at the next safe point (docs/reliability.md, Signals)
  const auto s = o.until_decided ? sweep::run_until_decided(o, std::cout) : sweep::run(o);
  if (s.held_by != 0) {
    std::printf("sweep %s is already running (pid %s holds %s): nothing to do; --join adds a worker\n",
                sweep::read_sweep(o.spec).name.c_str(), s.held_by > 0 ? std::to_string(s.held_by).c_str() : "?",
                s.lock_file.c_str());
    return 0;
  }
  std::printf("%d of %d runs done (%d ran now, %d already done), %d failed, %d diverged; %.0f s wall, CPU use %.0f%% of the cores given to jobs\n",
              s.done, s.total, s.ran, s.skipped, s.failed, s.diverged, s.wall_s, 100 * s.cpu_utilisation);
  return s.failed + s.diverged > 0 ? 1 : 0;
}

struct ReportCmd {
  std::string db = "results/motionlab.sqlite", sweep, formats = "md,tex,html", out = "results/report", compare;
  bool no_figures = false, fail_on_regression = false, allow_mixed = false;
};

// gnuplot for the figures, or empty (with a warning) when it is not installed.
std::string figure_tool(bool wanted) {
  if (!wanted) return "";
  std::string g = report::find_gnuplot();
  if (g.empty()) spdlog::warn("gnuplot not found: the report comes without figures (apt-get install gnuplot-nox)");
  return g;
}

int run_report(const ReportCmd& o) {
  if (!o.compare.empty()) {
    if (o.sweep.empty()) throw InputError("--compare: needs --sweep NAME");
    const auto c = report::compare_versions(o.db, o.sweep, o.compare);
    std::cout << report::render_comparison(c);
    if (o.fail_on_regression && c.worse > 0) {
      std::cerr << o.sweep << ": " << c.worse << " change(s) from " << c.before << " to " << c.after
                << " worse beyond the seed noise\n";
      return 1;
    }
    return 0;
  }
  if (o.fail_on_regression) throw InputError("--fail-on-regression: needs --compare OLD..NEW");
  for (const auto& p : report::write_reports(o.db, o.sweep, split(o.formats, ','), o.out, figure_tool(!o.no_figures), o.allow_mixed))
    std::cout << p.string() << "\n";
  return 0;
}

struct DemoCmd {
  int jobs = 2;  // two 1-thread jobs: 1.2x one 2-thread job on 2 cores (docs/reference.md, Threads)
  int scenes = 36;  // of the demo world, where it is generated (sweeps/demo.yaml); 0: the profile's
  std::string out = "results/report", db = "results/motionlab.sqlite", spec;
};

int run_demo(const DemoCmd& o) {
  install_stop_handlers();  // SIGTERM / SIGINT: stop at the next safe point (docs/reliability.md, Signals)
  const fs::path spec_file = o.spec.empty() ? resource_path("sweeps/demo.yaml") : fs::path(o.spec);
  const auto spec = sweep::read_sweep(spec_file);
  // The spec's own overrides apply (its dataset among them), as they do to every job of the sweep.
  std::vector<std::string> overrides;
  for (const auto& [k, v] : spec.overrides.items()) overrides.push_back(k + "=" + (v.is_string() ? v.get<std::string>() : v.dump()));
  const auto base = config::resolve_experiment(spec.base, overrides);
  const auto& d = base.config.data;
  // 1. The synthetic dataset (kept when already generated with the same settings).
  const fs::path dataset(d.dataset);
  if (!fs::exists(dataset / "synth.json")) {
    std::printf("[1/4] generating the synthetic dataset %s (profile %s)\n", dataset.string().c_str(), base.config.profile.c_str());
    data::synth::SynthOptions so;
    so.out = dataset;
    so.profile = base.config.profile == "paper" ? "cpu" : base.config.profile;
    so.version = d.version;
    so.overwrite = true;
    so.scenes = o.scenes;
    const auto s = data::synth::generate_dataset(so);
    std::printf("      %d scenes, %d sweeps in %.0f s\n", s.scenes, s.sweeps, s.seconds);
  } else {
    std::printf("[1/4] synthetic dataset %s: present\n", dataset.string().c_str());
  }
  // 2. The sample cache of the demo's data config.
  data::PrepareOptions po;
  po.dataset = dataset;
  po.version = d.version;
  po.data = d;
  po.out = data::default_cache_dir(base.config.runtime.cache_dir, d);
  std::printf("[2/4] preparing samples into %s\n", po.out.string().c_str());
  const auto ps = data::prepare_cache(po);
  std::printf("      %zu samples (%zu built, %zu kept) in %.0f s\n", ps.samples, ps.built, ps.reused, ps.seconds);
  // 3. The sweep.
  sweep::RunnerOptions ro;
  ro.spec = spec_file;
  ro.db = o.db;
  ro.jobs = o.jobs;
  std::printf("[3/4] running the sweep %s (%s) with %d parallel jobs\n", spec.name.c_str(), spec_file.string().c_str(), o.jobs);
  const auto rs = sweep::run(ro);
  std::printf("      %d of %d runs done (%d ran now, %d already done) in %.0f s (CPU use %.0f%%)\n", rs.done, rs.total, rs.ran,
              rs.skipped, rs.wall_s, 100 * rs.cpu_utilisation);
  // 4. The report.
  std::printf("[4/4] rendering the report\n");
  const auto files = report::write_reports(o.db, spec.name, {"md", "tex", "html"}, o.out, figure_tool(true));
  std::printf("report: %s\n", files.front().string().c_str());
  for (std::size_t i = 1; i < files.size(); ++i) std::printf("        %s\n", files[i].string().c_str());
  // The line a reader looks for: which of the demo's claims this run decides (docs/statistics.md).
  const auto claims = report::evaluate_claims(o.db, spec.name);
  std::string decided, open;
  int n_decided = 0;
  for (const auto& c : claims.claims) {
    const std::string v = c.verdict(), metric = c.metric.substr(0, c.metric.find('.'));
    if (v == "reproduced" || v == "reversed" || v == "equivalent") {
      decided += (decided.empty() ? "" : "; ") + c.text + " on " + metric + ": " + v;
      ++n_decided;
    } else {
      open += (open.empty() ? "" : ", ") + c.text + " on " + metric;
    }
  }
  std::printf("claims: %d of %zu decided (q < 0.05)%s%s%s\n", n_decided, claims.claims.size(), decided.empty() ? "" : ": ",
              decided.c_str(), open.empty() ? "" : ("; undecided: " + open).c_str());
  return rs.failed + rs.diverged > 0 ? 1 : 0;
}

void add_runner_options(CLI::App* c, sweep::RunnerOptions& o) {
  c->add_option("spec", o.spec, "Sweep spec (YAML)")->required();
  c->add_option("--db", o.db, "Results database")->capture_default_str();
  c->add_flag("--take-over-name", o.take_over_name,
              "This spec file takes over its sweep name from another spec file that registered it (that sweep's rows are replaced)");
}

}  // namespace

void add_sweep_commands(CLI::App& app, Action& action) {
  auto* s = app.add_subcommand("sweep", "Ablation sweeps: plan, run, status, submit and collect (SLURM)");
  s->require_subcommand(1);
  {
    auto o = std::make_shared<sweep::RunnerOptions>();
    auto* p = s->add_subcommand("plan", "The expanded jobs with run ids and states; no work done");
    add_runner_options(p, *o);
    p->add_flag("--until-decided", o->until_decided,
                "Also estimate the runs and CPU hours `sweep run --until-decided` would add, from the runs done so far");
    p->add_option("--max-seeds", o->max_seeds, "With --until-decided: seeds per row at most")->check(integer_in(2, 1000))->capture_default_str();
    p->callback([&action, o] {
      action = [o] {
        if (o->until_decided) sweep::plan_until_decided(*o, std::cout);
        else sweep::plan(*o, std::cout);
        return 0;
      };
    });
  }
  {
    auto o = std::make_shared<sweep::RunnerOptions>();
    auto* r = s->add_subcommand("run", "Run what is missing (done runs are skipped), in parallel within the core budget");
    add_runner_options(r, *o);
    r->add_option("--jobs", o->jobs, "Parallel training processes")->check(integer_in(1, 256))->capture_default_str();
    r->add_option("--threads-per-job", o->threads_per_job, "Threads per job (0 = cores / jobs)")->check(integer_in(0, 4096))->capture_default_str();
    r->add_option("--ranks-per-job", o->ranks_per_job,
                  "Data-parallel ranks per training (`train --nproc N`; they share the job's threads)")
        ->check(integer_in(1, 256))
        ->capture_default_str();
    r->add_flag("--rerun-failed", o->rerun_failed, "Also rerun failed runs");
    r->add_flag("--force", o->force, "Rerun every run, done ones included");
    r->add_flag("--fail-fast", o->fail_fast, "Stop claiming new runs after the first failure");
    r->add_flag("--rerun-on-new-code", o->rerun_on_new_code,
                "Runs done by another code version train again (both results stay in the store)");
    r->add_flag("--join", o->join,
                "Work beside a running `sweep run` of this spec (default: exit 0 when one holds the spec's lock)");
    r->add_option("--max-attempts", o->max_attempts, "Attempts per run before it is marked failed")->check(integer_in(1, 1000000))->capture_default_str();
    r->add_option("--stale-after", o->stale_s, "Seconds without heartbeat before a lease is taken over")->check(number_in(1, 1e7))->capture_default_str();
    r->add_flag("--until-decided", o->until_decided,
                "Add seeds in stages (3, 5, 8, 12, ...) to the rows of undecided claims until each is decided (docs/statistics.md)");
    r->add_option("--max-seeds", o->max_seeds, "With --until-decided: seeds per row at most (the last look)")
        ->check(integer_in(2, 1000))
        ->capture_default_str();
    r->add_option("--budget-hours", o->budget_hours, "With --until-decided: no stage that would end past this many wall-clock hours (0: none)")
        ->check(number_in(0, 1e6))
        ->capture_default_str();
    r->callback([&action, o] {
      action = [o] {
        if ((o->max_seeds != 12 || o->budget_hours != 0) && !o->until_decided)
          throw InputError("--max-seeds / --budget-hours: only with --until-decided");
        return run_sweep_run(*o);
      };
    });
  }
  {
    struct SubmitCmd {
      sweep::RunnerOptions runner;
      sweep::SubmitOptions submit;
    };
    auto o = std::make_shared<SubmitCmd>();
    auto* sb = s->add_subcommand("submit", "SLURM: an sbatch array of `sweep run` workers that drain the pending runs");
    add_runner_options(sb, o->runner);
    sb->add_option("--workers", o->submit.workers, "Array tasks (0 = one per pending run, at most 32)")->check(integer_in(0, 100000))->capture_default_str();
    sb->add_option("--cpus-per-task", o->submit.cpus_per_task, "Cores per worker (0 = this machine's)")->check(integer_in(0, 4096))->capture_default_str();
    sb->add_option("--partition", o->submit.partition, "SLURM partition");
    sb->add_option("--time", o->submit.time_limit, "Time limit per worker (SLURM format, e.g. 04:00:00)");
    sb->add_option("--mem", o->submit.mem, "Memory per worker (e.g. 16G)");
    sb->add_option("--sbatch-arg", o->submit.sbatch_args, "Extra #SBATCH line (repeatable), e.g. --constraint=a100");
    sb->add_option("--gpus-per-job", o->submit.gpus_per_job,
                   "GPUs per worker (--gres=gpu:G), each training data-parallel over G ranks, one GPU each")
        ->check(integer_in(0, 64))
        ->capture_default_str();
    sb->add_option("--out", o->submit.out_dir, "Folder for scripts and worker logs")->capture_default_str();
    sb->add_flag("--dry-run", o->submit.dry_run, "Write the script, do not submit");
    sb->add_option("--sbatch", o->submit.sbatch, "The sbatch command")->capture_default_str();
    sb->add_flag("--rerun-failed", o->runner.rerun_failed, "Also rerun failed runs");
    sb->add_option("--max-attempts", o->runner.max_attempts, "Attempts per run before it is marked failed")->check(integer_in(1, 1000000))->capture_default_str();
    sb->add_option("--stale-after", o->runner.stale_s, "Seconds without heartbeat before a lease is taken over")->check(number_in(1, 1e7))->capture_default_str();
    sb->callback([&action, o] { action = [o] { sweep::submit(o->runner, o->submit, std::cout); return 0; }; });
  }
  {
    auto o = std::make_shared<sweep::RunnerOptions>();
    auto squeue = std::make_shared<std::string>("squeue");
    auto* c = s->add_subcommand("collect", "Import finished runs, release runs of ended SLURM jobs, summarise");
    add_runner_options(c, *o);
    c->add_option("--squeue", *squeue, "The squeue command")->capture_default_str();
    c->add_flag("--archived", o->archived,
                "Import every finished run folder whatever dataset is here (archived runs whose world this machine lacks)");
    c->add_option("--code-version", o->pin_version,
                  "The sweep reads this code version's result of every run that has one (folders moved aside as "
                  "<run id>.code-<version> included), not the runs' newest");
    c->add_option("--manifest", o->manifest,
                  "A manifest of the store the runs came from (`motionlab results manifest`): the sweep's --until-decided "
                  "plan and the version it read of each run")
        ->check(CLI::ExistingFile);
    c->add_flag("--reevaluate", o->reevaluate,
                "Score every finished run again (eval RUN_DIR on test and val) before importing it, e.g. after an evaluator change");
    c->add_option("--threads-per-job", o->threads_per_job, "Threads of each evaluation (0 = all cores)")->check(integer_in(0, 4096))->capture_default_str();
    c->callback([&action, o, squeue] {
      action = [o, squeue] {
        const auto sum = sweep::collect(*o, std::cout, *squeue);
        return sum.failed + sum.diverged + sum.reevaluation_failures > 0 ? 1 : 0;
      };
    });
  }
  {
    auto o = std::make_shared<sweep::RunnerOptions>();
    auto* st = s->add_subcommand("status", "Counts of runs by state");
    add_runner_options(st, *o);
    st->callback([&action, o] { action = [o] { sweep::status(*o, std::cout); return 0; }; });
  }
  {
    auto o = std::make_shared<ReportCmd>();
    auto* r = app.add_subcommand("report", "Render paper-style tables from the results database");
    r->add_option("--sweep", o->sweep, "Sweep name (default: every sweep)");
    r->add_option("--format", o->formats, "Comma-separated: md, tex, html")->capture_default_str();
    r->add_option("--out", o->out, "Output folder")->capture_default_str();
    r->add_option("--compare", o->compare,
                  "OLD..NEW: two code versions of the sweep side by side (recorded versions, prefixes or git revisions)");
    r->add_flag("--fail-on-regression", o->fail_on_regression, "With --compare: exit 1 when a change is worse beyond the seed noise");
    r->add_option("--db", o->db, "Results database")->capture_default_str();
    r->add_flag("--no-figures", o->no_figures, "Tables only (no gnuplot figures)");
    r->add_flag("--allow-mixed", o->allow_mixed,
                "Decide claims whose rows mix code versions, thread counts or CPU kinds (default: undecided (mixed runs))");
    r->callback([&action, o] { action = [o] { return run_report(*o); }; });
  }
  {
    auto o = std::make_shared<DemoCmd>();
    auto* d = app.add_subcommand("demo", "Synthetic dataset -> prepare -> the demo sweep (Table 6 rows) -> report");
    d->add_option("--jobs", o->jobs, "Parallel training processes")->check(integer_in(1, 256))->capture_default_str();
    d->add_option("--out", o->out, "Report folder")->capture_default_str();
    d->add_option("--db", o->db, "Results database")->capture_default_str();
    d->add_option("--spec", o->spec, "Sweep spec (default: sweeps/demo.yaml)");
    d->add_option("--scenes", o->scenes, "Scenes of the synthetic world where the demo generates it (0: the profile's)")
        ->check(integer_in(0, 5000))->capture_default_str();
    d->callback([&action, o] { action = [o] { return run_demo(*o); }; });
  }
}

}  // namespace motionlab::cli
