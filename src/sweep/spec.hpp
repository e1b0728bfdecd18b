// Sweep specs: a base experiment and axes that expand to training jobs. Axes are `grid` (product),
// `zip` (lists advanced together) and `variants` (named rows, each a set of overrides, optionally with the
// paper's numbers); an axis may carry `when` (it applies only to rows matching); `exclude` drops rows;
// `seeds` repeats every row (a row that sets `seed` itself runs once with it). The order of rows is the order of the spec, which is the order of the report.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "config/experiment.hpp"

namespace motionlab::sweep {

// Limits (docs/reliability.md, "Limits"): jobs a spec may expand to (refused with the count before the
// rows are built), seeds it may list, and the largest seed (seeds are stored as 32-bit integers).
constexpr std::size_t kMaxJobs = 20000;
constexpr std::size_t kMaxSeeds = 1000;
constexpr std::int64_t kMaxSeed = 2147483647;

struct Axis {
  std::string kind;  // grid | zip | variants
  std::vector<std::string> keys;                            // grid / zip
  std::vector<std::vector<nlohmann::json>> values;          // grid / zip: per key its values
  struct Variant {
    std::string label;
    nlohmann::json set = nlohmann::json::object();          // dotted key -> value
    nlohmann::json reference = nlohmann::json::object();    // metric -> paper value
  };
  std::vector<Variant> variants;
  nlohmann::json when = nlohmann::json::object();           // dotted key -> value
};

struct SweepSpec {
  std::string name, title;
  std::filesystem::path file, base;
  nlohmann::json overrides = nlohmann::json::object();  // applied to every job
  std::vector<Axis> axes;
  std::vector<std::int64_t> seeds{0};
  std::vector<nlohmann::json> exclude;
  nlohmann::json report = nlohmann::json::object();  // columns, baseline, split, notes
  // `sweep run --until-decided` (sweep/sequential.cpp): null, or {"stages": [seeds per row at each look],
  // "extra_seeds": {row label: [seeds added to that row]}}. Kept in the store with the sweep, so every
  // later plan, run or collect of the spec keeps the added runs and the report judges the planned looks.
  nlohmann::json sequential;
  nlohmann::json to_json() const;                     // stored with the sweep in the database
};

struct Job {
  int row = 0;
  std::string label;
  std::int64_t seed = 0;
  nlohmann::json assignment = nlohmann::json::object();  // every override of the row (dotted key -> value)
  nlohmann::json reference = nlohmann::json::object();
  std::vector<std::string> overrides;                    // key=value, for `motionlab train`
  config::ResolvedExperiment experiment;
};

// InputError naming the file, the line and the key for a malformed spec.
SweepSpec read_sweep(const std::filesystem::path& file);
// Every job, rows in spec order, seeds innermost. InputError for an invalid override (naming the row).
std::vector<Job> expand(const SweepSpec& spec);
// The jobs of `sequential.extra_seeds` (the rows' added seeds); none when the spec has no plan.
std::vector<Job> expand_extra_seeds(const SweepSpec& spec);

}  // namespace motionlab::sweep
