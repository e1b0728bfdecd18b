#include "sweep/runner_detail.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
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
namespace motionlab::sweep::detail {

fs::path run_dir(const Job& j) { return fs::path(j.experiment.config.runtime.runs_dir) / j.experiment.run_id; }

// Done = status "done" with readable metrics, trained on the data the job's config describes now (a
// metrics.json cut short or damaged is not done: `train` evaluates the run again).
namespace {

bool finished_folder(const Job& j, const fs::path& dir, bool check_data) {
  if (!fs::exists(dir / "metrics.json") || !fs::exists(dir / "status.json")) return false;
  try {
    const json st = json::parse(read_file(dir / "status.json"));
    const auto& d = j.experiment.config.data;
    if (st.value("state", "") != "done") return false;
    if (check_data && st.value("data_hash", "") != data::data_config_hash(d, d.dataset, d.version)) return false;
    return json::parse(read_file(dir / "metrics.json")).is_object();
  } catch (...) {
    return false;
  }
}

}  // namespace

bool folder_done(const Job& j, bool check_data) { return finished_folder(j, run_dir(j), check_data); }

std::map<std::string, std::vector<fs::path>> aside_folders(const std::vector<Job>& jobs) {
  std::set<fs::path> dirs;
  for (const auto& j : jobs) dirs.insert(run_dir(j).parent_path());
  std::map<std::string, std::vector<fs::path>> out;
  std::error_code ec;
  for (const auto& dir : dirs) {  // each runs folder listed once
    if (!fs::is_directory(dir, ec)) continue;
    for (const auto& e : fs::directory_iterator(dir, ec)) {
      const std::string name = e.path().filename().string();
      const auto at = name.find(".code-");
      if (at != std::string::npos && e.is_directory(ec)) out[(dir / name.substr(0, at)).string()].push_back(e.path());
    }
  }
  for (auto& [id, v] : out) std::sort(v.begin(), v.end());
  return out;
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
fs::path archive_folder(const Job& j, const std::string& version) {
  const fs::path dir = run_dir(j);
  if (!fs::exists(dir)) return {};
  std::string tag;
  for (char ch : version) tag += std::isalnum(static_cast<unsigned char>(ch)) || ch == '+' || ch == '-' ? ch : '_';
  fs::path aside = dir.string() + ".code-" + tag;
  if (fs::exists(aside)) aside = aside.string() + "-" + std::to_string(std::time(nullptr));
  fs::rename(dir, aside);
  spdlog::info("run {}: result of code version {} kept in {}", j.experiment.run_id.substr(0, 12), version, aside.string());
  return aside;
}

void move_aside(store::Store& db, const Job& j, const std::string& version) {
  const fs::path aside = archive_folder(j, version);
  // Its figure and curves stay in the store under its version, for the sweeps that read it.
  if (!aside.empty() && finished_folder(j, aside, false)) db.import_run(j.experiment.run_id, aside, false);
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

std::optional<ManifestEntry> read_manifest(const fs::path& file, const std::string& sweep) {
  json m;
  try {
    m = json::parse(read_file(file));
  } catch (const json::exception& e) {
    throw InputError(file.string() + ": not a JSON manifest (" + e.what() + ")");
  }
  if (!m.is_object() || m.value("format", "") != "motionlab-sweeps")
    throw InputError(file.string() + ": format: expected \"motionlab-sweeps\" (a manifest of `motionlab results manifest`)");
  if (!m.contains("version") || m["version"] != 1)
    throw InputError(file.string() + ": version: expected 1 (a manifest of another motionlab)");
  if (!m.contains("sweeps") || !m["sweeps"].is_array()) throw InputError(file.string() + ": sweeps: expected a list");
  for (std::size_t k = 0; k < m["sweeps"].size(); ++k) {
    const json& e = m["sweeps"][k];
    const std::string at = file.string() + ": sweeps[" + std::to_string(k) + "]";
    if (!e.is_object() || !e.contains("name") || !e["name"].is_string()) throw InputError(at + ".name: expected a sweep name");
    if (e["name"] != sweep) continue;
    ManifestEntry out;
    if (e.contains("sequential")) {
      const json& q = e["sequential"];
      bool ok = q.is_object() && q.contains("stages") && q["stages"].is_array() && q.contains("extra_seeds") &&
                q["extra_seeds"].is_object();
      if (ok)
        for (const auto& st : q["stages"]) ok = ok && st.is_number_integer();
      if (ok)
        for (const auto& [label, seeds] : q["extra_seeds"].items()) {
          ok = ok && seeds.is_array();
          for (const auto& x : seeds) ok = ok && x.is_number_integer() && x.get<std::int64_t>() >= 0 && x.get<std::int64_t>() <= kMaxSeed;
        }
      if (!ok) throw InputError(at + ".sequential: expected {stages: [n, ...], extra_seeds: {row label: [seed, ...]}}");
      out.sequential = q;
    }
    if (e.contains("pins")) {
      if (!e["pins"].is_object()) throw InputError(at + ".pins: expected {run id: code version}");
      for (const auto& [run, v] : e["pins"].items()) {
        if (!v.is_string() || v.get<std::string>().empty()) throw InputError(at + ".pins." + run + ": expected a code version");
        out.pins[run] = v.get<std::string>();
      }
    }
    return out;
  }
  return std::nullopt;
}

// A sweep run with --until-decided keeps its plan and added seeds in the store: they are adopted here (the
// spec file does not carry them), or from a manifest (`collect --manifest`), and their jobs join the spec's.
void register_jobs(const RunnerOptions& o, store::Store& db, SweepSpec& spec, std::vector<Job>& jobs, const Registration& how) {
  if (spec.sequential.is_null() && !o.take_over_name)
    if (const auto old = db.find_sweep_spec(spec.name); old && old->contains("sequential")) spec.sequential = (*old)["sequential"];
  if (spec.sequential.is_null() && how.manifest && !how.manifest->sequential.is_null()) spec.sequential = how.manifest->sequential;
  for (auto& j : expand_extra_seeds(spec)) jobs.push_back(std::move(j));
  db.upsert_sweep(spec.name, spec.to_json(), o.take_over_name);
  const auto pins = how.pin ? db.pinned_versions(spec.name) : std::map<std::string, std::string>{};
  const auto asides = how.reimport ? aside_folders(jobs) : std::map<std::string, std::vector<fs::path>>{};
  for (const auto& j : jobs) {
    const std::string& id = j.experiment.run_id;
    db.add_sweep_run(spec.name, id, j.experiment.group_id, j.row, j.label, int(j.seed), j.experiment.canonical);
    // The run folder is the source of truth: a finished folder is imported, whatever the database says.
    const auto r = db.run(id);
    const bool done = folder_done(j, !o.archived);
    if (done && r && (r->state != "done" || how.reimport)) db.import_run(id, run_dir(j));
    if (!done && r && r->state == "done") db.reset(id);  // stale or deleted folder
    // Results of other code versions kept beside it: each one's result, the run's newest left as it is.
    if (how.reimport)
      if (const auto it = asides.find(run_dir(j).string()); it != asides.end())
        for (const auto& aside : it->second)
          if (finished_folder(j, aside, !o.archived)) db.import_run(id, aside, false);
    if (!how.pin) continue;
    // The version this sweep reads: the one asked for, else the manifest's (a run it names no version of
    // stays unpinned, as in the store it came from: it reads its newest), else the pin it has, else the
    // run's newest where it is done.
    std::string want;
    const auto pinned = pins.find(id);
    if (!o.pin_version.empty() && db.has_result(id, o.pin_version)) want = o.pin_version;
    else if (how.manifest) {
      if (const auto m = how.manifest->pins.find(id); m != how.manifest->pins.end() && db.has_result(id, m->second)) want = m->second;
    } else if (pinned != pins.end() && db.has_result(id, pinned->second)) want = pinned->second;
    else if (const auto now = db.run(id); now && now->state == "done") want = now->version;
    if (!want.empty() && (pinned == pins.end() || pinned->second != want)) db.pin_version(spec.name, id, want);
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
  // The child resolves the config from the files again: it must find the run the sweep planned.
  args.push_back("--expect-run-id");
  args.push_back(j.experiment.run_id);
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


}  // namespace motionlab::sweep::detail
