#include "config/reindex.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <set>

#include "config/experiment.hpp"
#include "core/error.hpp"
#include "core/fs.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::config {

namespace {

bool is_run_id(const std::string& s) {
  return s.size() == 64 && std::all_of(s.begin(), s.end(), [](char c) { return std::isxdigit(static_cast<unsigned char>(c)); });
}

// Rewrites the "run_id" (and group id / canonical form) a JSON file of the folder records.
void rename_inside(const fs::path& file, const ResolvedExperiment& exp) {
  if (!fs::exists(file)) return;
  json j = json::parse(read_file(file));
  if (!j.is_object()) return;
  if (j.contains("run_id")) j["run_id"] = exp.run_id;
  if (j.contains("group_id")) j["group_id"] = exp.group_id;
  if (j.contains("canonical")) j["canonical"] = exp.canonical;
  write_file_atomic(file, j.dump(2) + "\n");
}

}  // namespace

ReindexResult reindex_runs(const fs::path& runs_dir, bool dry_run,
                           const std::function<std::string(const ResolvedExperiment&)>& data_hash) {
  if (!fs::is_directory(runs_dir)) throw InputError(runs_dir.string() + ": no such runs folder");
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(runs_dir))
    if (e.is_directory() && is_run_id(e.path().filename().string()) && fs::exists(e.path() / "config.yaml"))
      dirs.push_back(e.path());
  std::sort(dirs.begin(), dirs.end());
  ReindexResult r;
  std::set<std::string> taken;  // new ids claimed by this pass (a dry run renames nothing)
  for (const auto& d : dirs) {
    const std::string old_id = d.filename().string();
    ResolvedExperiment exp;
    try {
      exp = resolve_experiment(d / "config.yaml", {});
    } catch (const InputError& e) {
      r.moves.push_back({old_id, "", std::string("unreadable config: ") + e.what()});
      ++r.skipped;
      continue;
    }
    if (exp.run_id == old_id) {
      ++r.unchanged;
      continue;
    }
    if (fs::exists(d / "status.json")) {
      std::string trained_on;
      try {
        trained_on = json::parse(read_file(d / "status.json")).value("data_hash", std::string());
      } catch (const json::exception&) {
      }
      const std::string now = data_hash(exp);
      if (!trained_on.empty() && trained_on != now) {
        r.moves.push_back({old_id, exp.run_id, "trained on other data (" + trained_on.substr(0, 12) + ", the config's data now " + now.substr(0, 12) + ")"});
        ++r.skipped;
        continue;
      }
    }
    // A folder in use (a training process holds its lock) is not moved under it.
    long holder = 0;
    const auto lock = FolderLock::try_acquire(d, &holder);
    if (!lock) {
      r.moves.push_back({old_id, exp.run_id, "in use by a running process" + (holder > 0 ? " (pid " + std::to_string(holder) + ")" : std::string())});
      ++r.skipped;
      continue;
    }
    const fs::path target = runs_dir / exp.run_id;
    if (fs::exists(target) || taken.count(exp.run_id)) {
      r.moves.push_back({old_id, exp.run_id, "the new id's folder exists already; both kept"});
      ++r.skipped;
      continue;
    }
    r.moves.push_back({old_id, exp.run_id, ""});
    taken.insert(exp.run_id);
    ++r.moved;
    if (dry_run) continue;
    // The records first, then the folder whole: a crash in between leaves a folder that the next
    // reindex moves.
    rename_inside(d / "config.json", exp);
    rename_inside(d / "metrics.json", exp);
    fs::rename(d, target);
  }
  return r;
}

}  // namespace motionlab::config
