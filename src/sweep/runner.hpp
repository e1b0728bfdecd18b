// Running a sweep: jobs are registered in the results store, claimed atomically (so two `sweep run` on one
// spec never run a job twice), executed as `motionlab train` child processes within the core budget, kept
// alive by a heartbeat on their lease (a stale lease is taken over), retried up to a bound with the reason
// recorded, and imported into the store when done. Completed runs (same config hash) are skipped.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "sweep/spec.hpp"

namespace motionlab::sweep {

struct RunnerOptions {
  std::filesystem::path spec, db = "results/motionlab.sqlite";
  int jobs = 1;             // parallel training processes
  int threads_per_job = 0;  // 0: the core budget divided by jobs
  int ranks_per_job = 1;    // > 1: each training is data-parallel (`train --nproc N`), its threads shared by the ranks
  bool rerun_failed = false, force = false, fail_fast = false;
  int max_attempts = 2;
  double stale_s = 60.0;    // a running lease without heartbeat for this long is taken over
  double heartbeat_s = 5.0;
  std::filesystem::path executable;  // the motionlab binary (default: this process's)
  bool reevaluate = false;  // collect: score every finished run again (test and val) before importing it
  // collect: import every finished run folder whatever dataset this machine has (archived runs restored
  // where their world is not, or can no longer be generated); the data hash check is skipped.
  bool archived = false;
  // collect: the sweep reads this code version's result of every run that has one (a folder moved aside
  // as <run id>.code-<version> included), e.g. a sweep whose shared runs another sweep trained again.
  std::string pin_version;
  // collect: a manifest of the store the runs came from (`motionlab results manifest`, scripts/results.sh):
  // the sweep's --until-decided plan (its added seeds) where this store has none, and the version it read of
  // each run.
  std::filesystem::path manifest;
  // run: a sweep holds an exclusive lock on its spec name (<database folder>/.sweep-<name>.lock) while it
  // runs, and a second `sweep run` of it exits at once (cron-safe). join = true skips the lock and works as
  // one more worker beside the holder (the runs' leases keep each run single); SLURM array tasks join.
  bool join = false;
  // run: a done run counts as done only for the code version running now (provenance.hpp); a result of
  // another version is kept in the store, its folder moved to <run id>.code-<version>, and the run retrained.
  bool rerun_on_new_code = false;
  // A spec whose name another spec file registered in the store is refused (its rows would silently be
  // replaced); true lets this file take the name over.
  bool take_over_name = false;
  // `--until-decided` (run_until_decided): seeds per row at most, and the wall-clock hours the added stages
  // may take (0: no limit).
  bool until_decided = false;
  int max_seeds = 12;
  double budget_hours = 0;
};

struct RunnerSummary {
  int total = 0, done = 0, failed = 0, diverged = 0, ran = 0, skipped = 0;
  double wall_s = 0, cpu_utilisation = 0;  // children's CPU time / (wall x cores used)
  long held_by = 0;  // > 0: another `sweep run` of this spec (this pid) holds the lock; nothing was done
  std::string lock_file;
};

// SLURM: `sweep submit` writes an sbatch array script whose tasks are `sweep run --jobs 1` workers on the
// same spec and database (each claims runs until none is left, so the lease machinery keeps every run
// single), submits it and records the array job; `sweep collect` imports finished run folders, releases
// the runs whose worker's SLURM job has ended (time limit, node failure, scancel) and summarises.
struct SubmitOptions {
  int workers = 0;        // array tasks (0: one per pending run, at most 32)
  int cpus_per_task = 0;  // 0: this machine's cores
  std::string partition, time_limit, mem;
  std::vector<std::string> sbatch_args;  // extra #SBATCH lines, e.g. "--gres=gpu:1"
  int gpus_per_job = 0;                  // > 0: --gres=gpu:G per worker and G data-parallel ranks per training
  bool dry_run = false;                  // write the script, do not submit
  std::filesystem::path out_dir = "results/slurm";
  std::string sbatch = "sbatch";
};

struct SubmitResult {
  std::filesystem::path script;
  std::string job_id;  // empty for a dry run or when nothing is pending
  int workers = 0, pending = 0;
};

SubmitResult submit(const RunnerOptions& runner, const SubmitOptions& options, std::ostream& out);

struct CollectSummary {
  int total = 0, done = 0, running = 0, pending = 0, failed = 0, diverged = 0, released = 0, active_jobs = 0;
  int reevaluated = 0, reevaluation_failures = 0;
};

// `squeue` is the command listing the queue's job ids (one per line).
CollectSummary collect(const RunnerOptions& runner, std::ostream& out, const std::string& squeue = "squeue");

// Registers the sweep and its jobs in the store and prints the plan (state of every job); no work done.
void plan(const RunnerOptions& options, std::ostream& out);
RunnerSummary run(const RunnerOptions& options);
void status(const RunnerOptions& options, std::ostream& out);

// `sweep run SPEC --until-decided`: runs the sweep, then adds seeds in stages (the spec's own seed count,
// then 5, 8, 12, ... up to max_seeds; report/stats.hpp default_stages) only to the rows of the claims not
// yet decided (their sequential p or TOST p below 0.05, report/verdict.hpp), and runs again, until every
// claim is decided, the rows reach max_seeds, or the next stage would pass budget_hours. The plan and the
// added seeds are kept with the sweep in the store (SweepSpec::sequential); the reports judge its claims at
// the planned looks with alpha spending (docs/statistics.md). Prints one line per stage.
RunnerSummary run_until_decided(const RunnerOptions& options, std::ostream& out);
// `sweep plan SPEC --until-decided`: the plan, then per undecided claim the seeds 80 % power needs at the
// effect seen so far, and the runs and CPU hours the stages up to them would add.
void plan_until_decided(const RunnerOptions& options, std::ostream& out);

}  // namespace motionlab::sweep
