#include "sweep/runner.hpp"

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

namespace {

fs::path run_dir(const Job& j) { return fs::path(j.experiment.config.runtime.runs_dir) / j.experiment.run_id; }

// Done = status "done" with readable metrics, trained on the data the job's config describes now (a
// metrics.json cut short or damaged is not done: `train` evaluates the run again).
bool folder_done(const Job& j) {
  const fs::path dir = run_dir(j);
  if (!fs::exists(dir / "metrics.json") || !fs::exists(dir / "status.json")) return false;
  try {
    const json st = json::parse(read_file(dir / "status.json"));
    const auto& d = j.experiment.config.data;
    if (st.value("state", "") != "done" || st.value("data_hash", "") != data::data_config_hash(d, d.dataset, d.version))
      return false;
    return json::parse(read_file(dir / "metrics.json")).is_object();
  } catch (...) {
    return false;
  }
}

// The code version of a finished run folder ("" when it has none).
std::string folder_version(const Job& j) {
  try {
    const json st = json::parse(read_file(run_dir(j) / "status.json"));
    return store::result_version(st.value("provenance", json::object()));
  } catch (...) {
    return "";
  }
}

// --rerun-on-new-code: a run folder of another code version moves aside (<run id>.code-<version>), kept.
void archive_folder(const Job& j, const std::string& version) {
  const fs::path dir = run_dir(j);
  if (!fs::exists(dir)) return;
  std::string tag;
  for (char ch : version) tag += std::isalnum(static_cast<unsigned char>(ch)) || ch == '+' || ch == '-' ? ch : '_';
  fs::path aside = dir.string() + ".code-" + tag;
  if (fs::exists(aside)) aside = aside.string() + "-" + std::to_string(std::time(nullptr));
  fs::rename(dir, aside);
  spdlog::info("run {}: result of code version {} kept in {}", j.experiment.run_id.substr(0, 12), version, aside.string());
}

// host:pid, plus the SLURM job id when the runner is a SLURM worker (`sweep collect` reads it back).
std::string owner_id() {
  char host[256] = {0};
  ::gethostname(host, sizeof host - 1);
  std::string id = std::string(host) + ":" + std::to_string(::getpid());
  if (const char* job = std::getenv("SLURM_JOB_ID"); job && *job) id += std::string(" slurm=") + job;
  return id;
}

// The SLURM job id in a lease owner ("host:pid slurm=123/0"), or empty.
std::string slurm_job_of(const std::string& owner) {
  const auto at = owner.find(" slurm=");
  if (at == std::string::npos) return "";
  std::string id = owner.substr(at + 7);
  const auto slash = id.find('/');
  if (slash != std::string::npos) id = id.substr(0, slash);
  return id;
}

// Runs argv, returns (exit code, stdout). RuntimeFailure when it cannot be started.
std::pair<int, std::string> capture(const std::vector<std::string>& args) {
  int fds[2];
  if (::pipe(fds) != 0) throw RuntimeFailure("pipe failed");
  const pid_t pid = ::fork();
  if (pid < 0) throw RuntimeFailure("fork failed");
  if (pid == 0) {
    ::dup2(fds[1], 1);
    ::close(fds[0]);
    ::close(fds[1]);
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execvp(argv[0], argv.data());
    _exit(127);
  }
  ::close(fds[1]);
  std::string out;
  char buf[4096];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    out.append(buf, std::size_t(n));
  }
  ::close(fds[0]);
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  const int rc = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + (WIFSIGNALED(st) ? WTERMSIG(st) : 0);
  if (rc == 127) throw RuntimeFailure("cannot run '" + args[0] + "' (not installed or not on PATH)");
  return {rc, out};
}

std::string shell_quote(const std::string& s) {
  std::string o = "'";
  for (char c : s) {
    if (c == '\'') o += "'\\''";
    else o += c;
  }
  return o + "'";
}

// reimport: import every finished folder again (`collect`), so that a run re-evaluated with `eval RUN_DIR`
// (or scored by a newer evaluator) reaches the reports.
// The spec is read and expanded before the store is opened (load_jobs), so a bad spec creates no store.
std::vector<Job> load_jobs(const RunnerOptions& o, SweepSpec& spec) {
  spec = read_sweep(o.spec);
  return expand(spec);
}

// A sweep run with --until-decided keeps its plan and added seeds in the store: they are adopted here (the
// spec file does not carry them) and their jobs join the spec's.
void register_jobs(const RunnerOptions& o, store::Store& db, SweepSpec& spec, std::vector<Job>& jobs, bool reimport = false) {
  if (spec.sequential.is_null() && !o.take_over_name)
    if (const auto old = db.find_sweep_spec(spec.name); old && old->contains("sequential")) spec.sequential = (*old)["sequential"];
  for (auto& j : expand_extra_seeds(spec)) jobs.push_back(std::move(j));
  db.upsert_sweep(spec.name, spec.to_json(), o.take_over_name);
  for (const auto& j : jobs) {
    db.add_sweep_run(spec.name, j.experiment.run_id, j.experiment.group_id, j.row, j.label, int(j.seed),
                     j.experiment.canonical);
    // The run folder is the source of truth: a finished folder is imported, whatever the database says.
    const auto r = db.run(j.experiment.run_id);
    const bool done = folder_done(j);
    if (done && r && (r->state != "done" || reimport)) db.import_run(j.experiment.run_id, run_dir(j));
    if (!done && r && r->state == "done") db.reset(j.experiment.run_id);  // stale or deleted folder
  }
}

// Runs `args` (args[0]: the executable) with stdout and stderr appended to `log`; returns its exit code
// (or -signal). The child dies with its parent.
int run_process(std::vector<std::string> args, const fs::path& log) {
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw RuntimeFailure("fork failed");
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) _exit(127);
    redirect_child_stdio(log.c_str(), true);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::setenv("MOTIONLAB_LOG_NO_TTY", "1", 1);
    ::execv(argv[0], argv.data());
    _exit(127);
  }
  // Polled, so that a stop request (SIGTERM / SIGINT to the runner) is passed on to the child, which stops
  // at its next batch; one that has not ended a minute later is killed.
  int st = 0;
  std::optional<std::chrono::steady_clock::time_point> asked;
  for (;;) {
    const pid_t r = ::waitpid(pid, &st, WNOHANG);
    if (r == pid) break;
    if (r < 0 && errno != EINTR) return -1;
    if (stop_requested() && !asked) {
      ::kill(pid, SIGTERM);
      asked = std::chrono::steady_clock::now();
    }
    if (asked && std::chrono::steady_clock::now() - *asked > std::chrono::seconds(60)) ::kill(pid, SIGKILL);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (WIFEXITED(st)) return WEXITSTATUS(st);
  if (WIFSIGNALED(st)) return -WTERMSIG(st);
  return -1;
}

int run_child(const RunnerOptions& o, const SweepSpec& spec, const Job& j, int threads) {
  const fs::path dir = run_dir(j);
  fs::create_directories(dir);
  std::vector<std::string> args{o.executable.string(), "train", fs::absolute(spec.base).string()};
  for (const auto& ov : j.overrides) args.push_back(ov);
  args.push_back("runtime.threads=" + std::to_string(threads));
  if (o.ranks_per_job > 1) {
    args.push_back("--nproc");
    args.push_back(std::to_string(o.ranks_per_job));
  }
  return run_process(std::move(args), dir / "sweep.log");
}

// The sample caches of the runs still to do, each data config once, before any training starts: a
// missing or incomplete one is built by a child `data prepare` with the first such run's config (its
// output in that run's folder, prepare.log). Runs whose cache cannot be built fail with that log named.
// Two workers that prepare one cache at once both write the same files atomically (prepare is
// incremental), so a SLURM array needs no extra lock.
void prepare_caches(const RunnerOptions& o, const SweepSpec& spec, const std::vector<Job>& jobs, store::Store& db,
                    int threads) {
  std::map<fs::path, std::vector<const Job*>> need;
  std::map<fs::path, bool> ready;  // per cache folder: the dataset fingerprint and manifest are read once
  for (const auto& j : jobs) {
    const auto r = db.run(j.experiment.run_id);
    if (r && !o.force && (r->state == "done" || r->state == "diverged" || (r->state == "failed" && !o.rerun_failed)))
      continue;
    const auto& d = j.experiment.config.data;
    const fs::path cache = data::default_cache_dir(j.experiment.config.runtime.cache_dir, d);
    auto it = ready.find(cache);
    if (it == ready.end()) it = ready.emplace(cache, data::cache_ready(cache, data::data_config_hash(d, d.dataset, d.version))).first;
    if (!it->second) need[cache].push_back(&j);
  }
  for (const auto& [cache, users] : need) {
    const Job& j = *users.front();
    const fs::path dir = run_dir(j), log = dir / "prepare.log";
    fs::create_directories(dir);
    std::vector<std::string> args{o.executable.string(), "data", "prepare", "--config", fs::absolute(spec.base).string(),
                                  "--threads", std::to_string(threads)};
    for (const auto& ov : j.overrides) args.push_back(ov);
    spdlog::info("sweep {}: preparing the sample cache {} for {} run(s) (log: {})", spec.name, cache.string(),
                 users.size(), log.string());
    const int rc = run_process(std::move(args), log);
    if (rc == 0) continue;
    spdlog::warn("sweep {}: data prepare of {} failed (exit {}; log: {})", spec.name, cache.string(), rc, log.string());
    for (const Job* u : users)
      db.set_state(u->experiment.run_id, "failed", "data prepare failed (log: " + log.string() + ")");
  }
}

// `eval RUN_DIR` on the test and val splits of every finished run of the sweep (each run once), so that a
// newer evaluator's metrics reach the reports; the children's output goes to the run's sweep.log.
void reevaluate(const RunnerOptions& o, std::ostream& out, CollectSummary& sum) {
  const SweepSpec spec = read_sweep(o.spec);
  const auto jobs = expand(spec);
  std::set<std::string> seen;
  std::vector<const Job*> todo;
  for (const auto& j : jobs)
    if (folder_done(j) && seen.insert(j.experiment.run_id).second) todo.push_back(&j);
  const int threads = o.threads_per_job > 0 ? o.threads_per_job : ThreadBudget::resolve(0).total;
  for (std::size_t k = 0; k < todo.size(); ++k) {
    const Job& j = *todo[k];
    const std::string dir = run_dir(j).string();
    bool ok = true;
    for (const char* split : {"test", "val"}) {
      const int rc = run_process({o.executable.string(), "--threads", std::to_string(threads), "eval", dir, "--split", split},
                                 run_dir(j) / "sweep.log");
      if (rc != 0) {
        out << "  " << dir << ": eval --split " << split << " failed (exit " << rc << ", see sweep.log)\n";
        ok = false;
      }
    }
    (ok ? sum.reevaluated : sum.reevaluation_failures) += 1;
    out << "  re-evaluated " << (k + 1) << "/" << todo.size() << " " << j.experiment.run_id.substr(0, 12) << " ["
        << j.label << "]" << (ok ? "" : " with errors") << "\n" << std::flush;
  }
}

}  // namespace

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

RunnerSummary run(const RunnerOptions& opt) {
  RunnerOptions o = opt;
  // /proc/self/exe (not its target): a child runs this very binary even if the file was rebuilt meanwhile.
  if (o.executable.empty()) o.executable = "/proc/self/exe";
  if (o.jobs < 1 || o.jobs > 256) throw InputError("--jobs: " + std::to_string(o.jobs) + " is out of range (1..256)");
  if (o.threads_per_job < 0 || o.threads_per_job > 4096)
    throw InputError("--threads-per-job: " + std::to_string(o.threads_per_job) + " is out of range (0..4096)");
  const int cores = ThreadBudget::resolve(0).total;
  const int threads = o.threads_per_job > 0 ? o.threads_per_job : std::max(1, cores / o.jobs);
  // The spec's lock first: a second invocation touches nothing.
  std::optional<FolderLock> lock;
  fs::path new_lock_file, new_folder;  // what this call created, removed again when the store cannot be opened
  SweepSpec spec;
  auto jobs = load_jobs(o, spec);
  {
    const SweepSpec& peek = spec;
    const fs::path folder = o.db.has_parent_path() ? o.db.parent_path() : fs::path(".");
    if (!fs::exists(folder)) new_folder = folder;
    fs::create_directories(folder);
    const std::string name = ".sweep-" + peek.name + ".lock";
    if (!fs::exists(folder / name)) new_lock_file = folder / name;
    if (!o.join) {
      long holder = 0;
      lock = FolderLock::try_acquire(folder, &holder, name);
      if (!lock) {
        RunnerSummary held;
        held.held_by = holder > 0 ? holder : -1;
        held.lock_file = (folder / name).string();
        return held;
      }
    }
  }
  std::unique_ptr<store::Store> opened;
  try {
    opened = std::make_unique<store::Store>(o.db);
  } catch (...) {
    std::error_code ec;
    if (!new_lock_file.empty()) fs::remove(new_lock_file, ec);
    lock.reset();
    if (!new_folder.empty()) fs::remove(new_folder, ec);  // only when empty
    throw;
  }
  store::Store& db = *opened;
  register_jobs(o, db, spec, jobs);
  std::map<std::string, const Job*> by_id;
  std::vector<std::string> job_ids;
  for (const auto& j : jobs) by_id[j.experiment.run_id] = &j, job_ids.push_back(j.experiment.run_id);
  const std::string code = provenance().code_version;
  if (o.rerun_on_new_code && !o.force) {
    int stale = 0;
    for (const auto& j : jobs) {
      const auto r = db.run(j.experiment.run_id);
      if (!r || r->state != "done" || r->version == code) continue;
      archive_folder(j, r->version);
      db.reset(j.experiment.run_id);
      ++stale;
    }
    if (stale) spdlog::info("sweep {}: {} run(s) done by other code versions retrain at {}", spec.name, stale, code);
  }
  if (o.force) {
    for (const auto& j : jobs) db.reset(j.experiment.run_id);
  }
  // Leases held by processes of this host that no longer exist (a killed sweep) are released at once;
  // leases of other hosts wait for --stale-after seconds without heartbeat.
  {
    char host[256] = {0};
    ::gethostname(host, sizeof host - 1);
    for (const auto& r : db.sweep_runs(spec.name)) {
      if (r.state != "running") continue;
      const auto colon = r.lease_owner.find(':');
      if (colon == std::string::npos || r.lease_owner.substr(0, colon) != host) continue;
      const pid_t pid = pid_t(std::atoi(r.lease_owner.c_str() + colon + 1));
      if (pid > 0 && ::kill(pid, 0) != 0 && errno == ESRCH) {
        db.set_state(r.run_id, "pending", "lease holder " + r.lease_owner + " died");
      }
    }
  }
  prepare_caches(o, spec, jobs, db, cores);
  RunnerSummary sum;
  sum.total = int(jobs.size());
  const auto t0 = std::chrono::steady_clock::now();
  const std::string owner = owner_id();
  std::atomic<bool> stop{false};
  int stopped = 0;  // runs a stop request interrupted (under mu)
  std::mutex mu;
  ProgressOptions po;
  po.unit = "runs";
  int already = 0;
  for (const auto& j : jobs) {
    const auto r = db.run(j.experiment.run_id);
    already += r && r->state == "done";
  }
  Progress bar("sweep " + spec.name, std::int64_t(jobs.size()), po);
  bar.advance(already);
  sum.skipped = already;

  auto worker = [&](int w) {
    store::Store local(o.db);  // one connection per worker thread
    const std::string me = owner + "/" + std::to_string(w);
    while (!stop && !stop_requested()) {
      const auto id = local.claim(spec.name, me, store::now_seconds(), o.stale_s, o.rerun_failed, o.max_attempts, &job_ids);
      if (!id) break;
      const Job& j = *by_id.at(*id);
      // A folder finished by an earlier (killed) sweep only needs importing; with --rerun-on-new-code, one
      // of another code version moves aside and the run trains.
      bool finished = !o.force && folder_done(j);
      if (finished && o.rerun_on_new_code) {
        const std::string v = folder_version(j);
        if (v != code) archive_folder(j, v), finished = false;
      }
      if (finished) {
        local.import_run(*id, run_dir(j));
        bar.advance();
        continue;
      }
      std::atomic<bool> running{true};
      std::mutex hb_mu;
      std::condition_variable hb_cv;
      std::thread hb([&] {
        store::Store hbdb(o.db);
        std::unique_lock<std::mutex> lk(hb_mu);
        while (running) {
          hb_cv.wait_for(lk, std::chrono::duration<double>(o.heartbeat_s));
          if (running) hbdb.heartbeat(*id, me, store::now_seconds());
        }
      });
      spdlog::info("sweep {}: running {} [{}]", spec.name, id->substr(0, 12), j.label);
      const int rc = run_child(o, spec, j, threads);
      {
        std::lock_guard<std::mutex> lk(hb_mu);
        running = false;
      }
      hb_cv.notify_all();
      hb.join();
      std::lock_guard<std::mutex> lk(mu);
      ++sum.ran;
      if (stop_requested() && !(rc == 0 && folder_done(j))) {
        // Stopped by the user, not failed: pending again, the attempt not counted.
        local.release(*id, std::string("stopped by ") + (stop_signal() == SIGINT ? "SIGINT" : "SIGTERM") + "; resumes at the next sweep run");
        ++stopped;
        continue;
      }
      if (rc == 0 && folder_done(j)) {
        local.import_run(*id, run_dir(j));
        bar.advance();
      } else if (rc == int(ExitCode::kDiverged)) {
        local.set_state(*id, "diverged", "NaN/Inf loss (see status.json)");
        spdlog::warn("sweep {}: run {} diverged", spec.name, id->substr(0, 12));
        bar.advance();
      } else {
        const std::string reason = rc < 0 ? "killed by signal " + std::to_string(-rc) : "exit code " + std::to_string(rc);
        const auto r = local.run(*id);
        const bool retry = r && r->attempts < o.max_attempts && rc != 2;
        local.set_state(*id, retry ? "pending" : "failed", reason + " (attempt " + std::to_string(r ? r->attempts : 0) +
                                                               ", log: " + (run_dir(j) / "sweep.log").string() + ")");
        spdlog::warn("sweep {}: run {} [{}] failed: {}{}", spec.name, id->substr(0, 12), j.label, reason,
                     retry ? ", will retry" : "");
        if (!retry) bar.advance();
        if (!retry && o.fail_fast) stop = true;
      }
    }
  };
  std::vector<std::thread> pool;
  for (int w = 0; w < std::min<int>(o.jobs, int(jobs.size())); ++w) pool.emplace_back(worker, w);
  for (auto& t : pool) t.join();
  bar.finish();
  if (stop_requested()) {
    int done_now = 0;
    for (const auto& j : jobs) {
      const auto r = db.run(j.experiment.run_id);
      done_now += r && r->state == "done";
    }
    throw Interrupted(stop_signal(), "sweep " + spec.name + ": " + std::to_string(done_now) + " of " + std::to_string(jobs.size()) +
                                         " runs done, " + std::to_string(stopped) + " stopped and pending again; run it again to resume");
  }
  sum.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  struct rusage ru{};
  ::getrusage(RUSAGE_CHILDREN, &ru);
  const double cpu = double(ru.ru_utime.tv_sec + ru.ru_stime.tv_sec) + 1e-6 * double(ru.ru_utime.tv_usec + ru.ru_stime.tv_usec);
  const int used = std::min(cores, std::min(o.jobs, sum.total) * threads);
  sum.cpu_utilisation = sum.wall_s > 0 && used > 0 ? cpu / (sum.wall_s * used) : 0.0;
  {
    int newer = 0;  // rows another runner registered from a changed spec while this one ran
    for (const auto& r : db.sweep_runs(spec.name)) newer += !by_id.count(r.run_id) && r.state != "done";
    if (newer)
      spdlog::warn("sweep {}: {} run(s) of a newer version of {} are not this runner's; `sweep run` with that "
                   "spec trains them", spec.name, newer, o.spec.string());
  }
  for (const auto& j : jobs) {
    const auto r = db.run(j.experiment.run_id);
    const std::string s = r ? r->state : "pending";
    sum.done += s == "done";
    sum.failed += s == "failed";
    sum.diverged += s == "diverged";
  }
  return sum;
}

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
  store::Store db(o.db);
  register_jobs(o, db, spec, jobs, true);  // imports finished folders, again if already done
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
  for (const auto& s : subs)
    out << "  SLURM job " << s.job_id << " (" << s.workers << " workers): "
        << (!queue_known ? "queue unknown (no squeue)" : active.count(s.job_id) ? "in the queue" : "finished") << "\n";
  if (sum.pending > 0 && sum.active_jobs == 0)
    out << "  " << sum.pending << " runs wait for workers: motionlab sweep submit " << o.spec.string() << "\n";
  return sum;
}

}  // namespace motionlab::sweep
