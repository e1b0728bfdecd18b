#include "sweep/runner_detail.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdlib>
#include <chrono>
#include <condition_variable>
#include <iostream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <ctime>
#include <mutex>
#include <optional>
#include <thread>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/process.hpp"
#include "core/progress.hpp"
#include "core/signals.hpp"
#include "core/strings.hpp"
#include "core/provenance.hpp"
#include "core/threads.hpp"
#include "data/prepare.hpp"
#include "store/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
namespace motionlab::sweep {

using namespace detail;

namespace {

// An #SBATCH line is read by sbatch, not by the shell, so its value cannot be quoted: a value with a line
// break (or any control character) would end the directive and start a shell line of the script. Refused.
void check_directive(const std::string& what, const std::string& value) {
  for (const char ch : value) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c == 0x7f)
      throw InputError(what + ": '" + one_line(value) + "' holds a control character (a line break?); an #SBATCH line cannot carry it");
  }
}

}  // namespace

SubmitResult submit(const RunnerOptions& o, const SubmitOptions& so, std::ostream& out) {
  check_directive("--partition", so.partition);
  check_directive("--time", so.time_limit);
  check_directive("--mem", so.mem);
  for (const auto& a : so.sbatch_args) check_directive("--sbatch-arg", a);
  check_directive("the working folder", fs::current_path().string());
  check_directive("--out", fs::absolute(so.out_dir).string());
  SweepSpec spec;
  auto jobs = load_jobs(o, spec);
  store::Store db(o.db);
  register_jobs(o, db, spec, jobs);
  SubmitResult res;
  for (const auto& j : jobs) {
    const auto r = db.run(j.experiment.run_id);
    const std::string st = r ? r->state : "pending";
    if (st == "pending" || (o.rerun_failed && st == "failed")) ++res.pending;
  }
  if (res.pending == 0) {
    out << spec.name << ": nothing to submit (" << jobs.size() << " runs, none pending)\n";
    return res;
  }
  res.workers = so.workers > 0 ? std::min(so.workers, res.pending) : std::min(res.pending, 32);
  const int cpus = so.cpus_per_task > 0 ? so.cpus_per_task : hardware_cores();
  char stamp[32];
  const std::time_t now = std::time(nullptr);
  std::strftime(stamp, sizeof stamp, "%Y%m%d-%H%M%S", std::gmtime(&now));
  const fs::path dir = fs::absolute(so.out_dir) / (spec.name + "-" + stamp);
  fs::create_directories(dir);
  const fs::path exe = o.executable.empty() ? fs::read_symlink("/proc/self/exe") : fs::absolute(o.executable);
  std::ostringstream sh;
  sh << "#!/bin/bash\n"
     << "# motionlab sweep " << spec.name << ": " << res.workers << " workers drain " << res.pending
     << " pending runs (written by `motionlab sweep submit`)\n"
     << "#SBATCH --job-name=" << "motionlab-" << spec.name << "\n"
     << "#SBATCH --array=0-" << res.workers - 1 << "\n"
     << "#SBATCH --ntasks=1\n"
     << "#SBATCH --cpus-per-task=" << cpus << "\n"
     << "#SBATCH --chdir=" << fs::current_path().string() << "\n"
     << "#SBATCH --output=" << (dir / "worker-%A_%a.log").string() << "\n";
  if (!so.partition.empty()) sh << "#SBATCH --partition=" << so.partition << "\n";
  if (!so.time_limit.empty()) sh << "#SBATCH --time=" << so.time_limit << "\n";
  if (!so.mem.empty()) sh << "#SBATCH --mem=" << so.mem << "\n";
  if (so.gpus_per_job > 0) sh << "#SBATCH --gres=gpu:" << so.gpus_per_job << "\n";
  for (const auto& a : so.sbatch_args) sh << "#SBATCH " << a << "\n";
  sh << "set -euo pipefail\n"
     << "exec " << shell_quote(exe.string()) << " sweep run " << shell_quote(fs::absolute(o.spec).string()) << " --db "
     << shell_quote(fs::absolute(o.db).string()) << " --jobs 1 --threads-per-job \"${SLURM_CPUS_PER_TASK:-" << cpus << "}\""
     << " --max-attempts " << o.max_attempts << " --stale-after " << o.stale_s << " --join"
     << (o.rerun_failed ? " --rerun-failed" : "")
     << (so.gpus_per_job > 1 ? " --ranks-per-job " + std::to_string(so.gpus_per_job) : std::string())
     << "\n";
  res.script = dir / "submit.sh";
  write_file_atomic(res.script, sh.str());
  fs::permissions(res.script, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
  if (so.dry_run) {
    out << "dry run: " << res.script.string() << " (" << res.workers << " workers for " << res.pending
        << " pending runs; submit with: sbatch " << res.script.string() << ")\n";
    return res;
  }
  const auto [rc, text] = capture({so.sbatch, "--parsable", res.script.string()});
  if (rc != 0) throw RuntimeFailure(so.sbatch + " failed (exit " + std::to_string(rc) + ") on " + res.script.string());
  res.job_id = text.substr(0, text.find_first_of(";\n"));
  if (res.job_id.empty()) throw RuntimeFailure(so.sbatch + " printed no job id for " + res.script.string());
  db.add_submission(spec.name, res.job_id, res.script.string(), res.workers);
  out << "submitted SLURM array job " << res.job_id << ": " << res.workers << " workers for " << res.pending
      << " pending runs; logs in " << dir.string() << "; follow with: motionlab sweep collect " << o.spec.string() << "\n";
  return res;
}

CollectSummary collect(const RunnerOptions& opt, std::ostream& out, const std::string& squeue) {
  RunnerOptions o = opt;
  if (o.executable.empty()) o.executable = "/proc/self/exe";
  CollectSummary sum;
  if (o.reevaluate) reevaluate(o, out, sum);
  SweepSpec spec;
  auto jobs = load_jobs(o, spec);
  // The manifest is read before the store is opened: a bad one leaves nothing written.
  std::optional<ManifestEntry> manifest;
  if (!o.manifest.empty()) manifest = read_manifest(o.manifest, spec.name);
  store::Store db(o.db);
  Registration how;
  how.reimport = true, how.pin = true;  // imports finished folders, again if already done
  how.manifest = manifest ? &*manifest : nullptr;
  if (!o.manifest.empty() && !manifest) spdlog::warn("{}: no sweep '{}' in it; collected from the folders alone", o.manifest.string(), spec.name);
  register_jobs(o, db, spec, jobs, how);
  const auto subs = db.submissions(spec.name);
  // The jobs SLURM still knows (array tasks are listed with their own job ids and as <array>_<task>).
  // squeue is asked only when something here came from SLURM.
  bool slurm_involved = !subs.empty();
  for (const auto& r : db.sweep_runs(spec.name))
    if (r.state == "running" && !slurm_job_of(r.lease_owner).empty()) slurm_involved = true;
  std::set<std::string> active;
  bool queue_known = false;
  if (slurm_involved) {
    try {
      const auto [rc, text] = capture({squeue, "-h", "-o", "%A %F %i"});
      if (rc == 0) {
        queue_known = true;
        std::istringstream in(text);
        for (std::string tok; in >> tok;) active.insert(tok);
      }
    } catch (const RuntimeFailure&) {
      // no SLURM client here: leases are left to --stale-after
    }
  }
  sum.total = int(jobs.size());
  for (const auto& s : subs) sum.active_jobs += active.count(s.job_id) ? 1 : 0;
  for (const auto& r : db.sweep_runs(spec.name)) {
    if (r.state != "running") continue;
    const std::string job = slurm_job_of(r.lease_owner);
    if (job.empty() || !queue_known || active.count(job)) continue;
    db.set_state(r.run_id, "pending", "SLURM job " + job + " ended before the run finished (lease " + r.lease_owner + ")");
    ++sum.released;
  }
  for (const auto& j : jobs) {
    const auto r = db.run(j.experiment.run_id);
    const std::string st = r ? r->state : "pending";
    sum.done += st == "done", sum.running += st == "running", sum.pending += st == "pending";
    sum.failed += st == "failed", sum.diverged += st == "diverged";
  }
  out << spec.name << ": " << sum.done << " of " << sum.total << " done, " << sum.running << " running, " << sum.pending
      << " pending, " << sum.failed << " failed, " << sum.diverged << " diverged";
  if (sum.released) out << "; " << sum.released << " released (their SLURM job ended)";
  if (o.reevaluate) out << "; " << sum.reevaluated << " re-evaluated" << (sum.reevaluation_failures ? ", " + std::to_string(sum.reevaluation_failures) + " failed to" : "");
  out << "\n";
  if (!o.pin_version.empty()) {
    const auto pins = db.pinned_versions(spec.name);
    int at = 0;
    for (const auto& j : jobs) at += pins.count(j.experiment.run_id) && pins.at(j.experiment.run_id) == o.pin_version;
    if (at == 0) {  // a mistyped version: say which ones there are (the folders' results are imported all the same)
      std::string known;
      for (const auto& v : db.versions(spec.name)) known += (known.empty() ? "" : ", ") + v.version;
      throw InputError("--code-version: no run of sweep " + spec.name + " has a result of version '" + o.pin_version +
                       "' (recorded: " + (known.empty() ? std::string("none") : known) + ")");
    }
    out << "  reads code version " << o.pin_version << " for " << at << " of " << jobs.size() << " runs"
        << (at < int(jobs.size()) ? " (the others have no result of it)" : "") << "\n";
  }
  for (const auto& s : subs)
    out << "  SLURM job " << s.job_id << " (" << s.workers << " workers): "
        << (!queue_known ? "queue unknown (no squeue)" : active.count(s.job_id) ? "in the queue" : "finished") << "\n";
  // What trains the pending runs: SLURM workers where the sweep was submitted, else a local runner.
  if (sum.pending > 0 && sum.active_jobs == 0)
    out << "  " << sum.pending << " runs wait for " << (slurm_involved ? "workers: motionlab sweep submit " : "a runner: motionlab sweep run ")
        << o.spec.string() << "\n";
  return sum;
}

}  // namespace motionlab::sweep
