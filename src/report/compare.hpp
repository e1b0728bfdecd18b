// `motionlab report --sweep NAME --compare OLD..NEW`: the results of two code versions of one sweep side by
// side. Per row and column: each version's mean +- std over seeds, the relative change, Welch's p over the
// seeds; a change with p < 0.05 moved beyond the seed noise and is flagged better or worse (errors: lower
// is better; accuracies: higher). Versions are recorded code versions (store.hpp), named in full, by a
// unique prefix, or by a git revision that resolves to one.
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "report/report.hpp"

namespace motionlab::report {

struct CompareCell {
  Cell before, after;
  bool has_delta = false, has_p = false;
  double delta = 0, p = 1;
  int flag = 0;  // +1 worse, -1 better (beyond the seed noise), 0 neither
};

struct CompareRow {
  std::string label;
  std::vector<CompareCell> cells;
};

struct Comparison {
  std::string sweep, title, split, before, after;  // before / after: the resolved code versions
  std::vector<std::string> columns;
  std::vector<CompareRow> rows;
  int worse = 0, better = 0;
  // The CPU kinds each version's results ran on (build_table's cpu_kinds); differing kinds are named in the
  // rendering, since the machine alone moves a result by about the seed noise.
  std::map<std::string, int> cpu_before, cpu_after;
};

// The recorded version that `name` means for the sweep: an exact version, a unique prefix of one, or a git
// revision (`git rev-parse` in the working directory) whose sha starts one. InputError listing the recorded
// versions otherwise.
std::string resolve_version(const std::filesystem::path& db, const std::string& sweep, const std::string& name);

// `range` is "OLD..NEW". InputError for a malformed range, an unknown sweep or version.
Comparison compare_versions(const std::filesystem::path& db, const std::string& sweep, const std::string& range);

std::string render_comparison(const Comparison& c);  // markdown

}  // namespace motionlab::report
