// Run folders named by the run ids of an older canonical form (before a key was left out of it, e.g. the
// PreSegNet schedule for methods without that stage) moved to the ids their configs have now, so that
// sweeps, `train` and reports find the recorded results instead of training them again.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace motionlab::config {

struct ReindexMove {
  std::string from, to;
  std::string skipped;  // why it was not moved ("" = moved or, on a dry run, would be)
};

struct ReindexResult {
  int unchanged = 0, moved = 0, skipped = 0;
  std::vector<ReindexMove> moves;
};

struct ResolvedExperiment;

// Every folder RUNS_DIR/<64 hex> with a config.yaml: its run id recomputed from that file; a folder whose
// id changed is renamed (atomically) and its config.json and metrics.json name the new id. Left where they
// are: a folder trained on other data than its config names now (status.json's data_hash against
// `data_hash(config)`; such a run describes no current experiment), and one whose new id is taken by
// another folder (both are kept). dry_run only reports.
ReindexResult reindex_runs(const std::filesystem::path& runs_dir, bool dry_run,
                           const std::function<std::string(const ResolvedExperiment&)>& data_hash);

}  // namespace motionlab::config
