// The SQLite results store (results/motionlab.sqlite by default): sweeps, runs (state machine with lease
// and heartbeat, attempts, reasons, timings, provenance), metrics, per-epoch curves, and a view with n,
// mean and std per group and metric. Versioned migrations, WAL, busy timeout, one transaction per import.
// A run folder's JSON is the source of truth; importing it again changes nothing.
#pragma once

#include <filesystem>
#include <functional>
#include <iosfwd>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;

namespace motionlab::store {

// Schema changes that an older build would misread bump this (it refuses a newer store). A table an older
// build can ignore is created on first use instead (`claims`), so that a newer build's `report` never locks
// a sweep that an older install is running out of its store.
constexpr int kSchemaVersion = 5;

struct SceneSumRow {
  long long scene = 0;
  double sum[4] = {0, 0, 0, 0}, count[4] = {0, 0, 0, 0};  // static, slow, fast, static_far
};

struct RunRow {
  std::string run_id, group_id, state, reason, lease_owner, config_json;
  std::string version;  // code version of the newest result ('' before the first)
  int attempts = 0;
  double heartbeat = 0;
};

struct GroupStat {
  std::string group_id, split, metric;
  int n = 0;
  double mean = 0, std = 0;
};

struct VersionRow {
  std::string version;
  int results = 0;
  double first = 0, last = 0;  // finished times of its oldest and newest result
  std::string git_sha;
};

struct Submission {
  std::string job_id, script;
  int workers = 0;
  double submitted = 0;
};

// One claim of a sweep as its report decided it (report/claims.hpp): a row of the table `claims`.
struct ClaimRecord {
  std::string claim, kind, from, to, metric;
  std::string expect;  // lower | higher | "" (the paper gives no direction)
  std::optional<double> paper_from, paper_to, paper_effect;
  double effect = 0, effect_lo = 0, effect_hi = 0;  // ratio of geometric means (errors) or points (accuracies)
  double p = 1, q = 1, q_tost = 1;
  std::string verdict;
  int runs_from = 0, runs_to = 0, collapsed_from = 0, collapsed_to = 0, seeds_needed = 0;
  std::string mixed;  // what the rows mix ("code versions, thread counts"), "" for none
};

class Store {
 public:
  // Opens (creating and migrating) the database. InputError for a newer schema or an unreadable file.
  explicit Store(const std::filesystem::path& path);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  // Runs fn in one IMMEDIATE transaction (retried while another writer holds the lock).
  void transaction(const std::function<void()>& fn);

  // Registers (or updates) a sweep and clears its row list. InputError when another spec file (spec's
  // `file`) holds the name already, unless take_over_name.
  void upsert_sweep(const std::string& name, const nlohmann::json& spec, bool take_over_name = false);
  // Registers a run of a sweep (row index and label); keeps an existing run's state.
  void add_sweep_run(const std::string& sweep, const std::string& run_id, const std::string& group_id, int row,
                     const std::string& label, int seed, const nlohmann::json& config);
  std::optional<RunRow> run(const std::string& run_id);
  std::vector<RunRow> sweep_runs(const std::string& sweep);

  // Claims a run of the sweep for `owner`: a pending one, or a running one whose heartbeat is older than
  // `stale_s`, or (rerun_failed) a failed one. Atomic across processes. Returns its id. With `among`, only
  // those run ids are candidates (a runner's own jobs: another runner may have registered a newer version
  // of the spec, with rows this one cannot train).
  std::optional<std::string> claim(const std::string& sweep, const std::string& owner, double now, double stale_s,
                                   bool rerun_failed, int max_attempts, const std::vector<std::string>* among = nullptr);
  void heartbeat(const std::string& run_id, const std::string& owner, double now);
  void set_state(const std::string& run_id, const std::string& state, const std::string& reason);
  void reset(const std::string& run_id);  // back to pending with 0 attempts (--force)
  // Back to pending without counting the attempt that claimed it (a run the user stopped).
  void release(const std::string& run_id, const std::string& reason);

  // Imports a finished run folder (metrics.json, train.jsonl, status.json, provenance): idempotent. Returns
  // the code version the result is kept under. current = false (a folder moved aside by --rerun-on-new-code,
  // <run id>.code-<version>): only that version's result (metrics, scene sums, provenance); the run's state,
  // newest version, curves and figure stay as they are.
  std::string import_run(const std::string& run_id, const std::filesystem::path& run_dir, bool current = true);
  bool has_result(const std::string& run_id, const std::string& version);

  // The code version a sweep reads of each of its runs (its "pin"): set where the sweep's own `sweep run`
  // finished or skipped a run and by `sweep collect`, so that another sweep's --rerun-on-new-code of a shared
  // run id does not move this sweep's rows. A run without a pin (or whose pinned result is not stored) reads
  // its newest result where it is done. Kept in a table made on first use (sweep_versions), which builds
  // before it ignore.
  void pin_version(const std::string& sweep, const std::string& run_id, const std::string& version);
  std::map<std::string, std::string> pinned_versions(const std::string& sweep);  // run id -> version
  // The TEMP view `sweep_results` of this connection (sweep, run_id, row, label, seed, state, version: the
  // version the sweep reads, NULL for none), made current for the pins stored now; call it before a query
  // that reads the view.
  void prepare_sweep_results();
  // Every sweep's record beside its run folders (scripts/results.sh archive): its spec file, its
  // --until-decided plan and its pins, sorted, so the same store gives the same bytes. `sweep collect
  // --manifest` reads it back.
  nlohmann::json manifest();

  // SLURM array jobs submitted for a sweep (`sweep submit`).
  void add_submission(const std::string& sweep, const std::string& job_id, const std::string& script, int workers);
  std::vector<Submission> submissions(const std::string& sweep);

  std::vector<GroupStat> group_stats(const std::string& split);
  // The code versions with results for runs of a sweep, oldest newest result first.
  std::vector<VersionRow> versions(const std::string& sweep);
  nlohmann::json sweep_spec(const std::string& name);
  std::optional<nlohmann::json> find_sweep_spec(const std::string& name);  // nullopt: no such sweep
  // Replaces the stored spec of a registered sweep and nothing else (its runs stay): the plan of
  // `sweep run --until-decided`.
  void set_sweep_spec(const std::string& name, const nlohmann::json& spec);
  std::vector<std::string> sweeps();
  // The view `results_wide` (one row per sweep, run and split; the config keys that vary between the runs
  // and every metric as columns; docs/results.md), written anew; import_run calls it.
  void refresh_results_view();
  // That view's rows as CSV (a header line) or JSON lines, of one sweep and one split when named; the row count.
  std::size_t export_results(std::ostream& out, const std::string& format, const std::string& sweep = "",
                             const std::string& split = "");
  // The claims of a sweep as `report` decided them last, replacing the ones before (one transaction).
  void replace_claims(const std::string& sweep, const std::vector<ClaimRecord>& claims);
  // The table `claims` as CSV or JSON lines (of one sweep when named); the row count (0, and nothing
  // written to the store, where no report has made the table yet).
  std::size_t export_claims(std::ostream& out, const std::string& format, const std::string& sweep = "");
  // One run's error sums and cell counts per scene of a split (static, slow, fast, static_far), by scene;
  // empty where its metrics have none (runs evaluated before them) or no import has made the table yet.
  std::vector<SceneSumRow> scene_sums(const std::string& run_id, const std::string& version, const std::string& split);
  sqlite3* handle() { return db_; }

 private:
  void exec(const std::string& sql);
  bool has_pins_table();
  std::vector<std::string> varying_config_keys();
  void check_export_args(const std::string& format, const std::string& sweep);  // InputError: a bad --format or --sweep
  void migrate();
  void open_schema();  // the opening reads and pragmas, then migrate(); StoreBusy where the lock is held
  sqlite3* db_ = nullptr;
  std::filesystem::path path_;
  int sweep_results_pins_ = -1;  // the TEMP view sweep_results: -1 not made, 0 made without pins, 1 with
};

double now_seconds();

// The busy timeout of every store connection: $MOTIONLAB_DB_BUSY_TIMEOUT seconds, default 30.
int busy_timeout_ms();

// A new database at an older schema version (1..kSchemaVersion): what a store written by an earlier
// motionlab looks like, for the migration tests.
void create_database_at_schema(const std::filesystem::path& path, int version);

// The code version a run folder's provenance (status.json) names: its code_version, else (folders of
// before code versions) the sha's first 12 digits with "+dirty" for a dirty tree, else "unrecorded".
std::string result_version(const nlohmann::json& provenance);

}  // namespace motionlab::store
