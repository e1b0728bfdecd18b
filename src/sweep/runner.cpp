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

void plan(const RunnerOptions& o, std::ostream& out) {
  SweepSpec spec;
  auto jobs = load_jobs(o, spec);
  store::Store db(o.db);
  register_jobs(o, db, spec, jobs);
  out << spec.name << ": " << jobs.size() << " jobs (" << spec.seeds.size() << " seed(s) per row), base "
      << spec.base.string() << "\n";
  int done = 0;
  for (const auto& j : jobs) {
    const auto r = db.run(j.experiment.run_id);
    const std::string state = r ? r->state : "pending";
    done += state == "done";
    char line[512];
    std::snprintf(line, sizeof line, "  %-8s %s  seed %-3lld %s%s\n", state.c_str(), j.experiment.run_id.substr(0, 12).c_str(),
                  (long long)j.seed, j.label.c_str(), r && !r->reason.empty() ? ("  (" + r->reason + ")").c_str() : "");
    out << line;
  }
  out << done << " of " << jobs.size() << " done\n";
  // The caches the jobs read (their folder names carry the data hash), and whether each is built.
  std::map<fs::path, std::pair<int, const config::DataConfig*>> caches;
  for (const auto& j : jobs) {
    const auto& d = j.experiment.config.data;
    auto& c = caches[data::default_cache_dir(j.experiment.config.runtime.cache_dir, d)];
    ++c.first, c.second = &d;
  }
  for (const auto& [dir, c] : caches) {
    const auto& d = *c.second;
    const bool ready = data::cache_ready(dir, data::data_config_hash(d, d.dataset, d.version));
    out << "cache " << dir.string() << ": " << c.first << " job(s), " << (ready ? "built" : "to prepare") << "\n";
  }
}

void status(const RunnerOptions& o, std::ostream& out) {
  SweepSpec spec;
  auto jobs = load_jobs(o, spec);
  store::Store db(o.db);
  register_jobs(o, db, spec, jobs);
  std::map<std::string, int> count;
  for (const auto& j : jobs) {
    const auto r = db.run(j.experiment.run_id);
    ++count[r ? r->state : "pending"];
  }
  out << spec.name << ":";
  for (const auto& [k, v] : count) out << " " << v << " " << k;
  out << " (of " << jobs.size() << ")\n";
}

namespace {

// The spec's lock (unless joining a running sweep) and the store; what this call created (the lock file,
// the store's folder) is removed again when the store cannot be opened. Null store: another process holds
// the lock, named in `held`.
struct Opened {
  std::optional<FolderLock> lock;
  std::unique_ptr<store::Store> db;
  RunnerSummary held;
};

Opened lock_and_open(const RunnerOptions& o, const SweepSpec& spec) {
  Opened r;
  fs::path new_lock_file, new_folder;
  const fs::path folder = o.db.has_parent_path() ? o.db.parent_path() : fs::path(".");
  if (!fs::exists(folder)) new_folder = folder;
  fs::create_directories(folder);
  const std::string name = ".sweep-" + spec.name + ".lock";
  if (!fs::exists(folder / name)) new_lock_file = folder / name;
  if (!o.join) {
    long holder = 0;
    r.lock = FolderLock::try_acquire(folder, &holder, name);
    if (!r.lock) {
      r.held.held_by = holder > 0 ? holder : -1;
      r.held.lock_file = (folder / name).string();
      return r;
    }
  }
  try {
    r.db = std::make_unique<store::Store>(o.db);
  } catch (...) {
    std::error_code ec;
    if (!new_lock_file.empty()) fs::remove(new_lock_file, ec);
    r.lock.reset();
    if (!new_folder.empty()) fs::remove(new_folder, ec);  // only when empty
    throw;
  }
  return r;
}

// --rerun-on-new-code: done runs of another code version move aside and are pending again; --force: every run.
void reset_what_retrains(const RunnerOptions& o, store::Store& db, const SweepSpec& spec, const std::vector<Job>& jobs,
                         const std::string& code) {
  if (o.rerun_on_new_code && !o.force) {
    int stale = 0;
    for (const auto& j : jobs) {
      const auto r = db.run(j.experiment.run_id);
      if (!r || r->state != "done") continue;
      if (r->version == code) {  // trained at this version already (by another sweep): this one reads it too
        db.pin_version(spec.name, j.experiment.run_id, code);
        continue;
      }
      move_aside(db, j, r->version);
      db.reset(j.experiment.run_id);
      ++stale;
    }
    if (stale) spdlog::info("sweep {}: {} run(s) done by other code versions retrain at {}", spec.name, stale, code);
  }
  if (o.force)
    for (const auto& j : jobs) db.reset(j.experiment.run_id);
  // --rerun-failed: a failed run trains again with its attempts counted afresh (--max-attempts of this
  // invocation); a run that used up its attempts would otherwise never be claimed again.
  if (o.rerun_failed && !o.force) {
    int failed = 0;
    for (const auto& j : jobs)
      if (const auto r = db.run(j.experiment.run_id); r && r->state == "failed") db.reset(j.experiment.run_id), ++failed;
    if (failed) spdlog::info("sweep {}: {} failed run(s) train again (--rerun-failed)", spec.name, failed);
  }
}

// Leases held by processes of this host that no longer exist (a killed sweep) are released at once;
// leases of other hosts wait for --stale-after seconds without heartbeat.
void release_dead_leases(store::Store& db, const SweepSpec& spec) {
  char host[256] = {0};
  ::gethostname(host, sizeof host - 1);
  for (const auto& r : db.sweep_runs(spec.name)) {
    if (r.state != "running") continue;
    const auto colon = r.lease_owner.find(':');
    if (colon == std::string::npos || r.lease_owner.substr(0, colon) != host) continue;
    const pid_t pid = pid_t(std::atoi(r.lease_owner.c_str() + colon + 1));
    if (pid > 0 && ::kill(pid, 0) != 0 && errno == ESRCH) db.set_state(r.run_id, "pending", "lease holder " + r.lease_owner + " died");
  }
}

// What the workers share.
struct Workers {
  Workers(const RunnerOptions& o_, const SweepSpec& spec_, std::string code_, int threads_, Progress& bar_, RunnerSummary& sum_)
      : o(o_), spec(spec_), code(std::move(code_)), owner(owner_id()), threads(threads_), bar(bar_), sum(sum_) {}
  const RunnerOptions& o;
  const SweepSpec& spec;
  std::map<std::string, const Job*> by_id;
  std::vector<std::string> job_ids;
  std::string code, owner;
  int threads = 1;
  Progress& bar;
  RunnerSummary& sum;
  std::atomic<bool> stop{false};
  int stopped = 0;  // runs a stop request interrupted (under mu)
  std::mutex mu;
};

// Trains one claimed run as a child process, with a heartbeat thread renewing its lease; its exit code.
int train_with_heartbeat(Workers& ws, const Job& j, const std::string& id, const std::string& me) {
  std::atomic<bool> running{true};
  std::mutex hb_mu;
  std::condition_variable hb_cv;
  std::thread hb([&] {
    store::Store hbdb(ws.o.db);
    std::unique_lock<std::mutex> lk(hb_mu);
    while (running) {
      hb_cv.wait_for(lk, std::chrono::duration<double>(ws.o.heartbeat_s));
      if (running) hbdb.heartbeat(id, me, store::now_seconds());
    }
  });
  spdlog::info("sweep {}: running {} [{}]", ws.spec.name, id.substr(0, 12), j.label);
  const int rc = run_child(ws.o, ws.spec, j, ws.threads);
  {
    std::lock_guard<std::mutex> lk(hb_mu);
    running = false;
  }
  hb_cv.notify_all();
  hb.join();
  return rc;
}

// Records how a child ended: done (imported), diverged, stopped by the user (pending again, the attempt not
// counted) or failed (pending again while attempts remain, except a bad-input exit).
void record_outcome(Workers& ws, store::Store& local, const Job& j, const std::string& id, int rc) {
  std::lock_guard<std::mutex> lk(ws.mu);
  ++ws.sum.ran;
  const bool done = rc == 0 && folder_done(j);
  if (stop_requested() && !done) {
    local.release(id, std::string("stopped by ") + (stop_signal() == SIGINT ? "SIGINT" : "SIGTERM") + "; resumes at the next sweep run");
    ++ws.stopped;
    return;
  }
  if (done) {
    local.pin_version(ws.spec.name, id, local.import_run(id, run_dir(j)));
    ws.bar.advance();
  } else if (rc == int(ExitCode::kDiverged)) {
    local.set_state(id, "diverged", "NaN/Inf loss (see status.json)");
    spdlog::warn("sweep {}: run {} diverged", ws.spec.name, id.substr(0, 12));
    ws.bar.advance();
  } else {
    const std::string reason = rc < 0 ? "killed by signal " + std::to_string(-rc) : "exit code " + std::to_string(rc);
    const auto r = local.run(id);
    const bool retry = r && r->attempts < ws.o.max_attempts && rc != 2;
    local.set_state(id, retry ? "pending" : "failed", reason + " (attempt " + std::to_string(r ? r->attempts : 0) +
                                                          ", log: " + (run_dir(j) / "sweep.log").string() + ")");
    spdlog::warn("sweep {}: run {} [{}] failed: {}{}", ws.spec.name, id.substr(0, 12), j.label, reason, retry ? ", will retry" : "");
    if (!retry) ws.bar.advance();
    if (!retry && ws.o.fail_fast) ws.stop = true;
  }
}

// A worker claims runs until none is left: a folder finished by an earlier (killed) sweep only needs
// importing (with --rerun-on-new-code one of another code version moves aside and trains); the rest train.
void work(Workers& ws, int w) {
  store::Store local(ws.o.db);  // one connection per worker thread
  const std::string me = ws.owner + "/" + std::to_string(w);
  while (!ws.stop && !stop_requested()) {
    // Failed runs are not claimed: --rerun-failed made them pending once at the start (reset_what_retrains).
    const auto id = local.claim(ws.spec.name, me, store::now_seconds(), ws.o.stale_s, false, ws.o.max_attempts, &ws.job_ids);
    if (!id) break;
    const Job& j = *ws.by_id.at(*id);
    bool finished = !ws.o.force && folder_done(j);
    if (finished && ws.o.rerun_on_new_code) {
      const std::string v = folder_version(j);
      if (v != ws.code) move_aside(local, j, v), finished = false;
    }
    if (finished) {
      local.pin_version(ws.spec.name, *id, local.import_run(*id, run_dir(j)));
      ws.bar.advance();
      continue;
    }
    record_outcome(ws, local, j, *id, train_with_heartbeat(ws, j, *id, me));
  }
}

int count_done(store::Store& db, const std::vector<Job>& jobs) {
  int n = 0;
  for (const auto& j : jobs) {
    const auto r = db.run(j.experiment.run_id);
    n += r && r->state == "done";
  }
  return n;
}

// The summary's timing, CPU use and final states.
void summarise(RunnerSummary& sum, store::Store& db, const RunnerOptions& o, const SweepSpec& spec, const std::vector<Job>& jobs,
               const std::map<std::string, const Job*>& by_id, int cores, int threads, double wall_s) {
  sum.wall_s = wall_s;
  struct rusage ru{};
  ::getrusage(RUSAGE_CHILDREN, &ru);
  const double cpu = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  const int used = std::min(cores, std::min(o.jobs, sum.total) * threads);
  sum.cpu_utilisation = sum.wall_s > 0 && used > 0 ? cpu / (sum.wall_s * used) : 0.0;
  int newer = 0;  // rows another runner registered from a changed spec while this one ran
  for (const auto& r : db.sweep_runs(spec.name)) newer += !by_id.count(r.run_id) && r.state != "done";
  if (newer)
    spdlog::warn("sweep {}: {} run(s) of a newer version of {} are not this runner's; `sweep run` with that spec trains them",
                 spec.name, newer, o.spec.string());
  for (const auto& j : jobs) {
    const auto r = db.run(j.experiment.run_id);
    const std::string s = r ? r->state : "pending";
    sum.done += s == "done";
    sum.failed += s == "failed";
    sum.diverged += s == "diverged";
  }
}

}  // namespace

RunnerSummary run(const RunnerOptions& opt) {
  RunnerOptions o = opt;
  // /proc/self/exe (not its target): a child runs this very binary even if the file was rebuilt meanwhile.
  if (o.executable.empty()) o.executable = "/proc/self/exe";
  if (o.jobs < 1 || o.jobs > 256) throw InputError("--jobs: " + std::to_string(o.jobs) + " is out of range (1..256)");
  if (o.threads_per_job < 0 || o.threads_per_job > 4096)
    throw InputError("--threads-per-job: " + std::to_string(o.threads_per_job) + " is out of range (0..4096)");
  const int cores = ThreadBudget::resolve(0).total;
  const int threads = o.threads_per_job > 0 ? o.threads_per_job : std::max(1, cores / o.jobs);
  SweepSpec spec;
  auto jobs = load_jobs(o, spec);
  Opened opened = lock_and_open(o, spec);  // the spec's lock first: a second invocation touches nothing
  if (!opened.db) return opened.held;
  store::Store& db = *opened.db;
  Registration how;
  how.pin = true;
  register_jobs(o, db, spec, jobs, how);
  const std::string code = provenance().code_version;
  reset_what_retrains(o, db, spec, jobs, code);
  release_dead_leases(db, spec);
  prepare_caches(o, spec, jobs, db, cores);
  RunnerSummary sum;
  sum.total = int(jobs.size());
  const auto t0 = std::chrono::steady_clock::now();
  ProgressOptions po;
  po.unit = "runs";
  sum.skipped = count_done(db, jobs);
  Progress bar("sweep " + spec.name, std::int64_t(jobs.size()), po);
  bar.advance(sum.skipped);
  Workers ws(o, spec, code, threads, bar, sum);
  for (const auto& j : jobs) ws.by_id[j.experiment.run_id] = &j, ws.job_ids.push_back(j.experiment.run_id);
  std::vector<std::thread> pool;
  for (int w = 0; w < std::min<int>(o.jobs, int(jobs.size())); ++w) pool.emplace_back(work, std::ref(ws), w);
  for (auto& t : pool) t.join();
  bar.finish();
  if (stop_requested())
    throw Interrupted(stop_signal(), "sweep " + spec.name + ": " + std::to_string(count_done(db, jobs)) + " of " +
                                         std::to_string(jobs.size()) + " runs done, " + std::to_string(ws.stopped) +
                                         " stopped and pending again; run it again to resume");
  summarise(sum, db, o, spec, jobs, ws.by_id, cores, threads, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  return sum;
}

}  // namespace motionlab::sweep
