// What the sweep runner's commands share (src/sweep/runner*.cpp): the jobs of a spec registered in the
// store, the run folders' state, and the child processes that train, prepare and evaluate.
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "store/store.hpp"
#include "sweep/runner.hpp"

namespace motionlab::sweep::detail {

std::filesystem::path run_dir(const Job& j);
// Done = status "done" with readable metrics, trained on the data the job's config describes now.
// check_data = false: a finished folder whatever the data hash (collect --archived).
bool folder_done(const Job& j, bool check_data = true);
std::string folder_version(const Job& j);  // the code version of a finished run folder ("" when none)
// --rerun-on-new-code: a run folder of another code version moves aside (<run id>.code-<version>), kept;
// the folder it moved to ("" when there was none).
std::filesystem::path archive_folder(const Job& j, const std::string& version);
// archive_folder, then the moved folder's result imported as that version's (its figure and curves kept
// for the sweeps that read it).
void move_aside(store::Store& db, const Job& j, const std::string& version);
std::string owner_id();                             // host:pid, plus " slurm=<job>" for a SLURM worker
std::string slurm_job_of(const std::string& owner);  // the SLURM job id in a lease owner, or empty
// Runs argv, returns (exit code, stdout). RuntimeFailure when it cannot be started.
std::pair<int, std::string> capture(const std::vector<std::string>& args);
std::string shell_quote(const std::string& s);
// The spec read and expanded before the store is opened, so a bad spec creates no store.
std::vector<Job> load_jobs(const RunnerOptions& o, SweepSpec& spec);
// A sweep's entry in a manifest (store.hpp Store::manifest): its plan and the version it read of each run.
struct ManifestEntry {
  nlohmann::json sequential;  // null: no plan
  std::map<std::string, std::string> pins;
};
// The entry of `sweep` in the manifest file (nullopt: the manifest has no such sweep); InputError naming the
// file and field for a manifest motionlab did not write.
std::optional<ManifestEntry> read_manifest(const std::filesystem::path& file, const std::string& sweep);

struct Registration {
  bool reimport = false;  // collect: import every finished folder again, and the <run id>.code-<version> ones
  bool pin = false;       // run, collect: the sweep reads the version of each done run it has no pin for
  const ManifestEntry* manifest = nullptr;  // collect --manifest
};
// Registers the spec and its jobs (adopting an --until-decided plan stored earlier, or the manifest's); a
// finished folder is imported (again with reimport), a done run whose folder is gone or stale is pending again.
void register_jobs(const RunnerOptions& o, store::Store& db, SweepSpec& spec, std::vector<Job>& jobs,
                   const Registration& how = {});
// The folders --rerun-on-new-code moved aside (<runs dir>/<run id>.code-<version>[-<time>]) in the jobs' runs
// folders, by the run folder they came from (run_dir), each runs folder listed once.
std::map<std::string, std::vector<std::filesystem::path>> aside_folders(const std::vector<Job>& jobs);
// Runs args (args[0]: the executable) with stdout and stderr appended to `log`; its exit code or -signal.
int run_process(std::vector<std::string> args, const std::filesystem::path& log);
int run_child(const RunnerOptions& o, const SweepSpec& spec, const Job& j, int threads);  // `train` of one job
// The sample caches of the runs still to do, each data config once, before any training starts.
void prepare_caches(const RunnerOptions& o, const SweepSpec& spec, const std::vector<Job>& jobs, store::Store& db, int threads);
// `eval RUN_DIR` on the test and val splits of every finished run of the sweep (`collect --reevaluate`).
void reevaluate(const RunnerOptions& o, std::ostream& out, CollectSummary& sum);

}  // namespace motionlab::sweep::detail
