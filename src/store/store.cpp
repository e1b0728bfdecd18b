#include "store/store.hpp"

#include <sqlite3.h>

#include <chrono>
#include <cstdlib>
#include <cmath>
#include <fstream>
#include <thread>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "store/stmt.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::store {

using namespace detail;

double now_seconds() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

namespace {


void sql_sqrt(sqlite3_context* ctx, int, sqlite3_value** v) {
  if (sqlite3_value_type(v[0]) == SQLITE_NULL) return sqlite3_result_null(ctx);
  sqlite3_result_double(ctx, std::sqrt(std::max(0.0, sqlite3_value_double(v[0]))));
}

const char* const kMigrations[] = {
    // 1: the first schema.
    R"(
CREATE TABLE sweeps (name TEXT PRIMARY KEY, spec_json TEXT NOT NULL, updated REAL NOT NULL);
CREATE TABLE runs (
  run_id TEXT PRIMARY KEY, group_id TEXT NOT NULL, config_json TEXT NOT NULL,
  state TEXT NOT NULL DEFAULT 'pending' CHECK (state IN ('pending','running','done','failed','diverged')),
  attempts INTEGER NOT NULL DEFAULT 0, lease_owner TEXT NOT NULL DEFAULT '', heartbeat REAL NOT NULL DEFAULT 0,
  reason TEXT NOT NULL DEFAULT '', created REAL NOT NULL, started REAL, finished REAL, train_seconds REAL,
  git_sha TEXT, git_dirty INTEGER, libtorch TEXT, host TEXT, dataset_hash TEXT, provenance_json TEXT);
CREATE TABLE sweep_runs (sweep TEXT NOT NULL, run_id TEXT NOT NULL, row INTEGER NOT NULL, label TEXT NOT NULL,
  seed INTEGER NOT NULL, PRIMARY KEY (sweep, run_id));
CREATE TABLE metrics (run_id TEXT NOT NULL, split TEXT NOT NULL, name TEXT NOT NULL, value REAL,
  PRIMARY KEY (run_id, split, name));
CREATE TABLE curves (run_id TEXT NOT NULL, stage TEXT NOT NULL, epoch INTEGER NOT NULL, name TEXT NOT NULL,
  value REAL, PRIMARY KEY (run_id, stage, epoch, name));
CREATE VIEW group_metrics AS
  SELECT r.group_id AS group_id, m.split AS split, m.name AS metric, COUNT(*) AS n, AVG(m.value) AS mean,
         CASE WHEN COUNT(*) > 1 THEN ml_sqrt((SUM(m.value * m.value) - COUNT(*) * AVG(m.value) * AVG(m.value)) / (COUNT(*) - 1))
              ELSE 0 END AS std
  FROM metrics m JOIN runs r ON r.run_id = m.run_id WHERE r.state = 'done' GROUP BY r.group_id, m.split, m.name;
)",
    // 2: figure data of a run (the BEV motion field of one test sample), as JSON.
    R"(
CREATE TABLE figures (run_id TEXT NOT NULL, name TEXT NOT NULL, data_json TEXT NOT NULL, PRIMARY KEY (run_id, name));
)",
    // 3: SLURM submissions of a sweep (`sweep submit`): the array job and its worker count.
    R"(
CREATE TABLE submissions (sweep TEXT NOT NULL, job_id TEXT NOT NULL, script TEXT NOT NULL, workers INTEGER NOT NULL,
  submitted REAL NOT NULL, PRIMARY KEY (sweep, job_id));
)",
    // 4: results per code version. Every finished result of a run id is kept with the code version that
    // produced it (results, metrics.version); runs.version names the newest, the one reports show by
    // default. Recorded results become the version their provenance names: the sha's first 12 digits,
    // "+dirty" for a dirty tree of before diff hashes, "unrecorded" without a sha.
    R"(
ALTER TABLE runs ADD COLUMN version TEXT NOT NULL DEFAULT '';
UPDATE runs SET version = CASE WHEN COALESCE(git_sha, '') IN ('', 'unknown') THEN 'unrecorded'
  ELSE substr(git_sha, 1, 12) || CASE WHEN git_dirty = 1 THEN '+dirty' ELSE '' END END
  WHERE state = 'done' OR run_id IN (SELECT run_id FROM metrics);
CREATE TABLE results (run_id TEXT NOT NULL, version TEXT NOT NULL, finished REAL, train_seconds REAL, git_sha TEXT,
  git_dirty INTEGER, diff_sha256 TEXT, libtorch TEXT, precision TEXT, host TEXT, dataset_hash TEXT, provenance_json TEXT,
  PRIMARY KEY (run_id, version));
INSERT INTO results SELECT run_id, version, finished, train_seconds, git_sha, git_dirty, '', libtorch,
  COALESCE(json_extract(config_json, '$.train.precision'), ''), host, dataset_hash, provenance_json
  FROM runs WHERE version != '';
CREATE TABLE metrics_v4 (run_id TEXT NOT NULL, version TEXT NOT NULL, split TEXT NOT NULL, name TEXT NOT NULL,
  value REAL, PRIMARY KEY (run_id, version, split, name));
INSERT INTO metrics_v4 SELECT m.run_id, COALESCE(r.version, ''), m.split, m.name, m.value
  FROM metrics m LEFT JOIN runs r ON r.run_id = m.run_id;
DROP VIEW group_metrics;
DROP TABLE metrics;
ALTER TABLE metrics_v4 RENAME TO metrics;
CREATE VIEW group_metrics AS
  SELECT r.group_id AS group_id, m.split AS split, m.name AS metric, COUNT(*) AS n, AVG(m.value) AS mean,
         CASE WHEN COUNT(*) > 1 THEN ml_sqrt((SUM(m.value * m.value) - COUNT(*) * AVG(m.value) * AVG(m.value)) / (COUNT(*) - 1))
              ELSE 0 END AS std
  FROM metrics m JOIN runs r ON r.run_id = m.run_id AND m.version = r.version WHERE r.state = 'done'
  GROUP BY r.group_id, m.split, m.name;
)",
    // 5: the thread count of each result (config.json runtime.threads; 0 where not recorded): claims over
    // runs of several thread counts are "mixed" (docs/statistics.md). Filled when a folder is imported.
    R"(
ALTER TABLE results ADD COLUMN threads INTEGER NOT NULL DEFAULT 0;
)"};

}  // namespace

void create_database_at_schema(const fs::path& path, int version) {
  if (version < 1 || version > kSchemaVersion) throw InputError("schema version " + std::to_string(version) + " does not exist");
  if (fs::exists(path)) throw InputError(path.string() + ": exists");
  sqlite3* db = nullptr;
  if (sqlite3_open(path.c_str(), &db) != SQLITE_OK) {
    sqlite3_close(db);
    throw InputError(path.string() + ": cannot create");
  }
  sqlite3_create_function(db, "ml_sqrt", 1, SQLITE_UTF8 | SQLITE_DETERMINISTIC, nullptr, sql_sqrt, nullptr, nullptr);
  std::string sql;
  for (int k = 0; k < version; ++k) sql += kMigrations[k];
  sql += "PRAGMA user_version = " + std::to_string(version) + ";";
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  const std::string msg = err ? err : "";
  sqlite3_free(err);
  sqlite3_close(db);
  if (rc != SQLITE_OK) throw RuntimeFailure(path.string() + ": " + msg);
}

int busy_timeout_ms() {
  if (const char* e = std::getenv("MOTIONLAB_DB_BUSY_TIMEOUT"); e && *e) {
    char* end = nullptr;
    const double v = std::strtod(e, &end);
    if (!*end && std::isfinite(v) && v >= 0 && v <= 86400) return int(v * 1000);
    throw InputError(std::string("MOTIONLAB_DB_BUSY_TIMEOUT: expected seconds in [0, 86400], got '") + e + "'");
  }
  return 30000;
}

Store::Store(const fs::path& path) : path_(path) {
  if (!path.parent_path().empty()) fs::create_directories(path.parent_path());
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_FULLMUTEX, nullptr) !=
      SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw InputError(path.string() + ": cannot open the results database (" + msg + ")");
  }
  sqlite3_busy_timeout(db_, busy_timeout_ms());
  sqlite3_create_function(db_, "ml_sqrt", 1, SQLITE_UTF8 | SQLITE_DETERMINISTIC, nullptr, sql_sqrt, nullptr, nullptr);
  // SQLite answers BUSY at once, without the busy handler, in a few lock states (a connection that closes
  // runs the last checkpoint and drops the WAL while this one opens): the opening reads are retried until
  // the busy timeout, as a transaction's BEGIN is.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(busy_timeout_ms());
  try {
    for (;;) {
      try {
        open_schema();
        break;
      } catch (const StoreBusy&) {
        if (std::chrono::steady_clock::now() >= deadline) throw;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
      }
    }
  } catch (const StoreBusy&) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  } catch (const RuntimeFailure& e) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw InputError(path.string() + ": not a usable results database (" + e.what() + ")");
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

Store::~Store() {
  if (db_) sqlite3_close(db_);
}

void Store::open_schema() {
  // The schema version first: a store of a newer motionlab is refused before anything (the journal mode
  // included) is written into it.
  {
    Stmt v(db_, "PRAGMA user_version");
    v.step();
    if (v.integer(0) > kSchemaVersion)
      throw InputError(path_.string() + ": database schema version " + std::to_string(v.integer(0)) +
                       " is newer than this build's (" + std::to_string(kSchemaVersion) + "); use a newer motionlab");
    // A negative version once indexed the migrations before their start (signal 11).
    if (v.integer(0) < 0)
      throw InputError(path_.string() + ": database schema version " + std::to_string(v.integer(0)) +
                       " is not one motionlab writes (a damaged or foreign database)");
  }
  // A store that is already in WAL mode and at this schema is opened without a write (so `report` and
  // `sweep status` read beside a writer that holds the lock).
  std::string mode;
  {
    Stmt m(db_, "PRAGMA journal_mode");  // finalized before the change (an open statement is a transaction)
    m.step();
    mode = m.text(0);
  }
  if (mode != "wal") exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=NORMAL");
  exec("PRAGMA foreign_keys=ON");
  migrate();
}

void Store::exec(const std::string& sql) {
  char* err = nullptr;
  if (const int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err); rc != SQLITE_OK) {
    const std::string msg = err ? err : "error";
    sqlite3_free(err);
    if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) throw StoreBusy(locked_message(db_));
    throw RuntimeFailure("sqlite: " + msg);
  }
}

void Store::migrate() {
  int current = 0;
  {
    Stmt v(db_, "PRAGMA user_version");
    v.step();
    current = v.integer(0);
  }
  if (current == kSchemaVersion) return;
  transaction([&] {
    int version = 0;
    {
      Stmt v(db_, "PRAGMA user_version");  // finalized before the migrations (DROP TABLE needs no open statement)
      v.step();
      version = v.integer(0);
    }
    if (version > kSchemaVersion) {
      throw InputError(path_.string() + ": database schema version " + std::to_string(version) +
                       " is newer than this build's (" + std::to_string(kSchemaVersion) + "); use a newer motionlab");
    }
    for (int k = version; k < kSchemaVersion; ++k) exec(kMigrations[k]);
    if (version < kSchemaVersion) exec("PRAGMA user_version = " + std::to_string(kSchemaVersion));
  });
}

void Store::transaction(const std::function<void()>& fn) {
  // Each BEGIN waits up to the busy timeout itself; the retries (SQLite returns BUSY at once in some lock
  // states) end at the same deadline, so a held lock costs one busy timeout, not 200 of them.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(busy_timeout_ms());
  for (;;) {
    const int rc = sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr);
    if (rc == SQLITE_BUSY && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    if (rc == SQLITE_BUSY || rc == SQLITE_LOCKED) throw StoreBusy(locked_message(db_));
    if (rc != SQLITE_OK) throw RuntimeFailure(path_.string() + ": cannot start a transaction (" + sqlite3_errmsg(db_) + ")");
    break;
  }
  try {
    fn();
    exec("COMMIT");
  } catch (...) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
    throw;
  }
}

namespace {

// The spec file a stored sweep row came from, as an absolute path ("" when it records none): file_abs
// (written since 2026-12-19), else its `file` resolved against the working folder.
fs::path spec_file_of(const json& spec) {
  if (!spec.is_object()) return {};
  if (spec.contains("file_abs") && spec["file_abs"].is_string()) return fs::path(spec["file_abs"].get<std::string>());
  if (spec.contains("file") && spec["file"].is_string() && !spec["file"].get<std::string>().empty())
    return fs::absolute(spec["file"].get<std::string>()).lexically_normal();
  return {};
}

bool same_file(const fs::path& a, const fs::path& b) {
  if (a == b) return true;
  std::error_code ec;
  if (fs::exists(a, ec) && fs::exists(b, ec)) return fs::equivalent(a, b, ec);
  return false;
}

}  // namespace

void Store::upsert_sweep(const std::string& name, const json& spec_in, bool take_over_name) {
  json spec = spec_in;
  const fs::path file = spec_file_of(spec);
  if (!file.empty()) spec["file_abs"] = file.string();
  transaction([&] {
    // A second spec file with another file's sweep name would silently replace that sweep's rows: refused,
    // naming both files, unless the user says so (--take-over-name).
    Stmt q(db_, "SELECT spec_json FROM sweeps WHERE name = ?1");
    q.bind(1, name);
    if (q.step() && !take_over_name && !file.empty()) {
      json old;
      try {
        old = json::parse(q.text(0));
      } catch (...) {
      }
      const fs::path holder = spec_file_of(old);
      if (!holder.empty() && !same_file(holder, file))
        throw InputError(file.string() + ": name: sweep '" + name + "' is already registered in " + path_.string() +
                         " by " + holder.string() + "; give this spec another name, or pass --take-over-name to replace its rows");
    }
    Stmt(db_, "INSERT INTO sweeps(name, spec_json, updated) VALUES (?1, ?2, ?3) ON CONFLICT(name) DO UPDATE SET spec_json = ?2, updated = ?3")
        .bind(1, name).bind(2, spec.dump()).bind(3, now_seconds()).step();
    Stmt(db_, "DELETE FROM sweep_runs WHERE sweep = ?1").bind(1, name).step();
  });
}

void Store::add_sweep_run(const std::string& sweep, const std::string& run_id, const std::string& group_id, int row,
                          const std::string& label, int seed, const json& config) {
  transaction([&] {
    Stmt(db_, "INSERT OR IGNORE INTO runs(run_id, group_id, config_json, created) VALUES (?1, ?2, ?3, ?4)")
        .bind(1, run_id).bind(2, group_id).bind(3, config.dump()).bind(4, now_seconds()).step();
    Stmt(db_, "INSERT OR REPLACE INTO sweep_runs(sweep, run_id, row, label, seed) VALUES (?1, ?2, ?3, ?4, ?5)")
        .bind(1, sweep).bind(2, run_id).bind(3, row).bind(4, label).bind(5, seed).step();
  });
}

static RunRow read_run(const Stmt& s) {
  RunRow r;
  r.run_id = s.text(0), r.group_id = s.text(1), r.state = s.text(2), r.attempts = s.integer(3);
  r.lease_owner = s.text(4), r.heartbeat = s.real(5), r.reason = s.text(6), r.config_json = s.text(7);
  r.version = s.text(8);
  return r;
}

std::optional<RunRow> Store::run(const std::string& run_id) {
  Stmt s(db_, "SELECT run_id, group_id, state, attempts, lease_owner, heartbeat, reason, config_json, version FROM runs WHERE run_id = ?1");
  s.bind(1, run_id);
  if (!s.step()) return std::nullopt;
  return read_run(s);
}

std::vector<RunRow> Store::sweep_runs(const std::string& sweep) {
  Stmt s(db_, "SELECT r.run_id, r.group_id, r.state, r.attempts, r.lease_owner, r.heartbeat, r.reason, r.config_json, r.version "
              "FROM sweep_runs w JOIN runs r ON r.run_id = w.run_id WHERE w.sweep = ?1 ORDER BY w.row, w.seed");
  s.bind(1, sweep);
  std::vector<RunRow> out;
  while (s.step()) out.push_back(read_run(s));
  return out;
}

std::optional<std::string> Store::claim(const std::string& sweep, const std::string& owner, double now, double stale_s,
                                        bool rerun_failed, int max_attempts, const std::vector<std::string>* among) {
  std::optional<std::string> got;
  transaction([&] {
    Stmt s(db_, "SELECT r.run_id FROM sweep_runs w JOIN runs r ON r.run_id = w.run_id WHERE w.sweep = ?1 AND ("
                "(r.state = 'pending') OR (r.state = 'running' AND r.heartbeat < ?2) OR "
                "(?3 = 1 AND r.state = 'failed' AND r.attempts < ?4)) AND "
                "(?5 IS NULL OR r.run_id IN (SELECT value FROM json_each(?5))) ORDER BY w.row, w.seed LIMIT 1");
    s.bind(1, sweep).bind(2, now - stale_s).bind(3, rerun_failed ? 1 : 0).bind(4, max_attempts);
    if (among) s.bind(5, json(*among).dump());
    if (!s.step()) return;
    got = s.text(0);
    Stmt(db_, "UPDATE runs SET state = 'running', lease_owner = ?2, heartbeat = ?3, attempts = attempts + 1, "
              "started = ?3, reason = '' WHERE run_id = ?1")
        .bind(1, *got).bind(2, owner).bind(3, now).step();
  });
  return got;
}

void Store::heartbeat(const std::string& run_id, const std::string& owner, double now) {
  transaction([&] {
    Stmt(db_, "UPDATE runs SET heartbeat = ?3 WHERE run_id = ?1 AND lease_owner = ?2 AND state = 'running'")
        .bind(1, run_id).bind(2, owner).bind(3, now).step();
  });
}

void Store::set_state(const std::string& run_id, const std::string& state, const std::string& reason) {
  transaction([&] {
    Stmt(db_, "UPDATE runs SET state = ?2, reason = ?3, finished = ?4, lease_owner = CASE WHEN ?2 = 'running' THEN lease_owner ELSE '' END WHERE run_id = ?1")
        .bind(1, run_id).bind(2, state).bind(3, reason).bind(4, now_seconds()).step();
  });
}

void Store::release(const std::string& run_id, const std::string& reason) {
  transaction([&] {
    Stmt(db_, "UPDATE runs SET state = 'pending', attempts = MAX(attempts - 1, 0), reason = ?2, lease_owner = '' WHERE run_id = ?1")
        .bind(1, run_id).bind(2, reason).step();
  });
}

void Store::reset(const std::string& run_id) {
  transaction([&] {
    Stmt(db_, "UPDATE runs SET state = 'pending', attempts = 0, reason = '', lease_owner = '' WHERE run_id = ?1").bind(1, run_id).step();
  });
}

std::vector<VersionRow> Store::versions(const std::string& sweep) {
  Stmt s(db_, "SELECT x.version, COUNT(*), MIN(x.finished), MAX(x.finished), MAX(x.git_sha) FROM results x "
              "JOIN sweep_runs w ON w.run_id = x.run_id WHERE w.sweep = ?1 GROUP BY x.version ORDER BY MAX(x.finished)");
  s.bind(1, sweep);
  std::vector<VersionRow> out;
  while (s.step()) out.push_back({s.text(0), s.integer(1), s.real(2), s.real(3), s.text(4)});
  return out;
}

void Store::add_submission(const std::string& sweep, const std::string& job_id, const std::string& script, int workers) {
  transaction([&] {
    Stmt(db_, "INSERT OR REPLACE INTO submissions(sweep, job_id, script, workers, submitted) VALUES (?1, ?2, ?3, ?4, ?5)")
        .bind(1, sweep).bind(2, job_id).bind(3, script).bind(4, workers).bind(5, now_seconds()).step();
  });
}

std::vector<Submission> Store::submissions(const std::string& sweep) {
  Stmt s(db_, "SELECT job_id, script, workers, submitted FROM submissions WHERE sweep = ?1 ORDER BY submitted");
  s.bind(1, sweep);
  std::vector<Submission> out;
  while (s.step()) out.push_back({s.text(0), s.text(1), s.integer(2), s.real(3)});
  return out;
}

std::vector<GroupStat> Store::group_stats(const std::string& split) {
  Stmt s(db_, "SELECT group_id, split, metric, n, mean, std FROM group_metrics WHERE split = ?1");
  s.bind(1, split);
  std::vector<GroupStat> out;
  while (s.step()) out.push_back({s.text(0), s.text(1), s.text(2), s.integer(3), s.real(4), s.real(5)});
  return out;
}

json Store::sweep_spec(const std::string& name) {
  Stmt s(db_, "SELECT spec_json FROM sweeps WHERE name = ?1");
  s.bind(1, name);
  if (!s.step()) throw InputError(path_.string() + ": no sweep named '" + name + "'");
  return json::parse(s.text(0));
}

std::optional<json> Store::find_sweep_spec(const std::string& name) {
  Stmt s(db_, "SELECT spec_json FROM sweeps WHERE name = ?1");
  s.bind(1, name);
  if (!s.step()) return std::nullopt;
  return json::parse(s.text(0));
}

void Store::set_sweep_spec(const std::string& name, const json& spec) {
  transaction([&] {
    Stmt(db_, "UPDATE sweeps SET spec_json = ?2, updated = ?3 WHERE name = ?1").bind(1, name).bind(2, spec.dump()).bind(3, now_seconds()).step();
  });
}

std::vector<std::string> Store::sweeps() {
  Stmt s(db_, "SELECT name FROM sweeps ORDER BY name");
  std::vector<std::string> out;
  while (s.step()) out.push_back(s.text(0));
  return out;
}

}  // namespace motionlab::store
