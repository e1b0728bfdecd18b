#include "sweep/spec.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <set>

#include "core/config/schema.hpp"
#include "core/config/yaml_guard.hpp"
#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/strings.hpp"
#include "report/claims.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::sweep {

namespace {

[[noreturn]] void fail(const fs::path& file, const YAML::Node& n, const std::string& key, const std::string& what) {
  std::string where = file.string();
  if (n.IsDefined() && n.Mark().line >= 0) where += ":" + std::to_string(n.Mark().line + 1);
  throw InputError(where + ": " + key + ": " + what);
}

json to_json(const YAML::Node& n) {
  if (n.IsScalar()) {
    const std::string s = n.Scalar();
    if (n.Tag() == "!") return s;  // quoted
    // The config reader's number syntax (decimal only: no hex float, no "inf"), so a spec and a config agree
    // on what a number is.
    if (std::int64_t i = 0; config::parse_number(s, i)) return i;
    if (double d = 0; config::parse_number(s, d)) return d;
    if (s == "true" || s == "false") return s == "true";
    if (s == "null" || s == "~") return nullptr;
    return s;
  }
  if (n.IsSequence()) {
    json a = json::array();
    for (const auto& e : n) a.push_back(to_json(e));
    return a;
  }
  if (n.IsMap()) {
    json o = json::object();
    for (const auto& kv : n) o[kv.first.as<std::string>()] = to_json(kv.second);
    return o;
  }
  return nullptr;
}

// A flat mapping of dotted keys (nested mappings are flattened: {train: {epochs: 3}} -> train.epochs).
void flatten(const json& j, const std::string& prefix, json& out) {
  for (const auto& [k, v] : j.items()) {
    const std::string key = prefix.empty() ? k : prefix + "." + k;
    if (v.is_object()) flatten(v, key, out);
    else out[key] = v;
  }
}

void check_keys(const fs::path& file, const YAML::Node& n, const std::string& where, const std::set<std::string>& allowed) {
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    if (!allowed.count(k)) {
      std::string list;
      for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
      fail(file, kv.first, where.empty() ? k : where + "." + k, "unknown key (expected one of: " + list + ")");
    }
  }
}

std::string yaml_value(const json& v) {
  if (v.is_string()) {
    // Quote only when YAML would read it as something else.
    const std::string s = v.get<std::string>();
    return s;
  }
  return v.dump();  // numbers, booleans, lists in flow form are valid YAML
}

bool matches(const json& assignment, const json& cond) {
  for (const auto& [k, v] : cond.items()) {
    if (!assignment.contains(k) || assignment[k] != v) return false;
  }
  return true;
}

}  // namespace

json SweepSpec::to_json() const {
  json axes_j = json::array();
  for (const auto& a : axes) {
    json x{{"kind", a.kind}, {"when", a.when}};
    if (a.kind == "variants") {
      json vs = json::array();
      for (const auto& v : a.variants) vs.push_back({{"label", v.label}, {"set", v.set}, {"reference", v.reference}});
      x["variants"] = vs;
    } else {
      json kv = json::object();
      for (std::size_t i = 0; i < a.keys.size(); ++i) kv[a.keys[i]] = a.values[i];
      x["values"] = kv;
    }
    axes_j.push_back(x);
  }
  json j{{"name", name}, {"title", title}, {"file", file.string()}, {"base", base.string()}, {"overrides", overrides},
         {"axes", axes_j}, {"seeds", seeds}, {"exclude", exclude}, {"report", report}};
  if (!sequential.is_null()) j["sequential"] = sequential;
  return j;
}

std::vector<Job> expand_extra_seeds(const SweepSpec& spec) {
  if (!spec.sequential.is_object() || !spec.sequential.contains("extra_seeds")) return {};
  const json& extra = spec.sequential["extra_seeds"];
  std::set<std::int64_t> all;
  for (const auto& [label, seeds] : extra.items())
    for (const auto& sd : seeds) all.insert(sd.get<std::int64_t>());
  if (all.empty()) return {};
  SweepSpec more = spec;
  more.seeds.assign(all.begin(), all.end());
  std::vector<Job> out;
  for (auto& j : expand(more)) {
    if (!extra.contains(j.label)) continue;
    const auto& mine = extra[j.label];
    if (std::find(mine.begin(), mine.end(), json(j.seed)) != mine.end()) out.push_back(std::move(j));
  }
  return out;
}

static SweepSpec read_sweep_checked(const fs::path& file);

SweepSpec read_sweep(const fs::path& file) {
  // Whatever a value's YAML shape (a mapping where a name is expected, a text that is no number), the
  // answer is one InputError naming the file and the line (found by the spec fuzz target).
  try {
    return read_sweep_checked(file);
  } catch (const YAML::Exception& e) {
    throw InputError(file.string() + (e.mark.line >= 0 ? ":" + std::to_string(e.mark.line + 1) : "") + ": " + e.msg);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(file.string() + ": " + e.what());
  } catch (const fs::filesystem_error& e) {
    throw InputError(file.string() + ": " + e.code().message() + ": " + e.path1().string().substr(0, 200));
  }
}

// The spec's `seeds`: distinct integers in [0, kMaxSeed], at most kMaxSeeds of them.
static std::vector<std::int64_t> read_seeds(const fs::path& file, const YAML::Node& n) {
  if (!n.IsSequence() || n.size() == 0) fail(file, n, "seeds", "expected a non-empty list of integers");
  if (n.size() > kMaxSeeds) fail(file, n, "seeds", std::to_string(n.size()) + " seeds, more than the " + std::to_string(kMaxSeeds) + " a sweep may list");
  std::vector<std::int64_t> seeds;
  std::set<std::int64_t> seen;
  for (const auto& e : n) {
    const json v = e.IsScalar() ? to_json(e) : json();
    // Seeds are stored as 32-bit integers: 2^32 was once stored as seed 0.
    if (!v.is_number_integer() || v.get<std::int64_t>() < 0 || v.get<std::int64_t>() > kMaxSeed)
      fail(file, e, "seeds", "'" + (e.IsScalar() ? one_line(e.Scalar()) : std::string("a non-scalar")) + "' is not a seed (an integer in [0, " + std::to_string(kMaxSeed) + "])");
    if (!seen.insert(v.get<std::int64_t>()).second) fail(file, e, "seeds", "seed " + std::to_string(v.get<std::int64_t>()) + " is listed twice");
    seeds.push_back(v.get<std::int64_t>());
  }
  return seeds;
}

// A grid or zip axis: keys to non-empty lists (a zip's of one length).
static void read_grid_axis(const fs::path& file, const YAML::Node& a, const std::string& where, Axis& ax) {
  ax.kind = a["grid"] ? "grid" : "zip";
  const auto& m = a[ax.kind];
  if (!m.IsMap() || m.size() == 0) fail(file, m, where + "." + ax.kind, "expected a mapping of keys to lists");
  std::size_t len = 0;
  for (const auto& kv : m) {
    const std::string key = kv.first.as<std::string>();
    if (!kv.second.IsSequence() || kv.second.size() == 0) {
      fail(file, kv.second, where + "." + ax.kind + "." + key, "expected a non-empty list of values");
    }
    if (ax.kind == "zip" && len && kv.second.size() != len) {
      fail(file, kv.second, where + ".zip." + key,
           "has " + std::to_string(kv.second.size()) + " values, the other zipped keys " + std::to_string(len));
    }
    len = kv.second.size();
    ax.keys.push_back(key);
    std::vector<json> vals;
    for (const auto& e : kv.second) vals.push_back(to_json(e));
    ax.values.push_back(vals);
  }
}

// A variants axis: labelled rows, each with the keys it sets and the paper's numbers for it.
static void read_variants_axis(const fs::path& file, const YAML::Node& a, const std::string& where, Axis& ax) {
  ax.kind = "variants";
  const auto& vs = a["variants"];
  if (!vs.IsSequence() || vs.size() == 0) fail(file, vs, where + ".variants", "expected a non-empty list");
  std::set<std::string> labels;
  for (std::size_t j = 0; j < vs.size(); ++j) {
    const auto& v = vs[j];
    const std::string vw = where + ".variants[" + std::to_string(j) + "]";
    if (!v.IsMap()) fail(file, v, vw, "expected a mapping with label and set");
    check_keys(file, v, vw, {"label", "set", "reference"});
    if (!v["label"]) fail(file, v, vw + ".label", "missing");
    Axis::Variant var;
    var.label = v["label"].as<std::string>();
    if (!labels.insert(var.label).second) fail(file, v["label"], vw + ".label", "duplicate label '" + var.label + "'");
    if (v["set"]) {
      if (!v["set"].IsMap()) fail(file, v["set"], vw + ".set", "expected a mapping of keys to values");
      flatten(to_json(v["set"]), "", var.set);
    }
    if (v["reference"]) var.reference = to_json(v["reference"]);
    ax.variants.push_back(var);
  }
}

static std::vector<Axis> read_axes(const fs::path& file, const YAML::Node& axes) {
  if (!axes.IsSequence()) fail(file, axes, "axes", "expected a list of axes");
  std::vector<Axis> out;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const auto& a = axes[i];
    const std::string where = "axes[" + std::to_string(i) + "]";
    if (!a.IsMap()) fail(file, a, where, "expected a mapping with grid, zip or variants");
    check_keys(file, a, where, {"grid", "zip", "variants", "when"});
    Axis ax;
    int kinds = 0;
    for (const char* k : {"grid", "zip", "variants"}) kinds += a[k] ? 1 : 0;
    if (kinds != 1) fail(file, a, where, "exactly one of grid, zip, variants");
    if (a["when"]) {
      if (!a["when"].IsMap()) fail(file, a["when"], where + ".when", "expected a mapping of keys to values");
      flatten(to_json(a["when"]), "", ax.when);
    }
    if (a["grid"] || a["zip"]) read_grid_axis(file, a, where, ax);
    else read_variants_axis(file, a, where, ax);
    out.push_back(ax);
  }
  return out;
}

// `exclude` and `report` (its keys and calibration rows; the claims are checked against the rows later).
static void read_exclude_and_report(const fs::path& file, const YAML::Node& root, SweepSpec& s) {
  if (root["exclude"]) {
    if (!root["exclude"].IsSequence()) fail(file, root["exclude"], "exclude", "expected a list of mappings");
    for (const auto& e : root["exclude"]) {
      if (!e.IsMap()) fail(file, e, "exclude", "expected a mapping of keys to values");
      json f = json::object();
      flatten(to_json(e), "", f);
      s.exclude.push_back(f);
    }
  }
  if (root["report"]) {
    check_keys(file, root["report"], "report", {"columns", "baseline", "split", "notes", "higher_is_better", "claims", "calibration", "claim_kind"});
    const auto& cal = root["report"]["calibration"];
    if (cal) {
      if (!cal.IsSequence()) fail(file, cal, "report.calibration", "expected a list (zero_motion)");
      for (const auto& e : cal)
        if (!e.IsScalar() || e.Scalar() != "zero_motion") fail(file, e, "report.calibration", "unknown calibration row (zero_motion)");
    }
    s.report = to_json(root["report"]);
  }
}

static SweepSpec read_sweep_checked(const fs::path& file) {
  if (!fs::exists(file)) throw InputError(file.string() + ": no such sweep spec");
  if (fs::is_directory(file)) throw InputError(file.string() + ": a folder, not a sweep spec");
  const std::string text = read_file(file, config::kMaxYamlBytes);
  if (const auto bad = find_invalid_utf8(text)) {
    const int line = 1 + int(std::count(text.begin(), text.begin() + std::ptrdiff_t(*bad), '\n'));
    throw InputError(file.string() + ":" + std::to_string(line) + ": invalid UTF-8 at byte " + std::to_string(*bad));
  }
  // One document, no NUL, bounded size, depth and alias expansion, no duplicate key (yaml_guard.hpp).
  const YAML::Node root = config::load_yaml_guarded(text, file.string(), true);
  if (!root.IsMap()) throw InputError(file.string() + ": a sweep spec is a mapping");
  check_keys(file, root, "", {"name", "title", "base", "overrides", "axes", "seeds", "exclude", "report"});
  SweepSpec s;
  s.file = file;
  if (root["name"] && !root["name"].IsScalar()) fail(file, root["name"], "name", "expected a name");
  s.name = root["name"] ? root["name"].as<std::string>() : file.stem().string();
  // The name becomes file names (lock, report, figures, SLURM folder) and a SLURM job name: one rule for all.
  if (const std::string why = name_problem(s.name); !why.empty()) {
    const std::string shown = one_line(s.name.substr(0, 120));
    if (root["name"]) fail(file, root["name"], "name", "'" + shown + "' is not a valid sweep name: it " + why);
    fail(file, root, "name", "the file's stem '" + shown + "' is not a valid sweep name (it " + why + "); set name:");
  }
  s.title = root["title"] ? root["title"].as<std::string>() : s.name;
  if (!root["base"]) fail(file, root, "base", "missing (the experiment config every job starts from)");
  s.base = (file.parent_path() / root["base"].as<std::string>()).lexically_normal();
  if (!fs::exists(s.base)) fail(file, root["base"], "base", "no such file: " + s.base.string());
  if (root["overrides"]) {
    if (!root["overrides"].IsMap()) fail(file, root["overrides"], "overrides", "expected a mapping of keys to values");
    flatten(to_json(root["overrides"]), "", s.overrides);
  }
  if (root["seeds"]) s.seeds = read_seeds(file, root["seeds"]);
  if (root["axes"]) s.axes = read_axes(file, root["axes"]);
  read_exclude_and_report(file, root, s);
  return s;
}

static std::vector<Job> expand_checked(const SweepSpec& spec);

std::vector<Job> expand(const SweepSpec& spec) {
  // A value the YAML reader let through that JSON cannot hold (bytes that are no UTF-8 after YAML's escapes,
  // found by fuzz_sweep_spec) is bad input of the spec, not a crash.
  try {
    return expand_checked(spec);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(spec.file.string() + ": " + e.what());
  } catch (const YAML::Exception& e) {
    throw InputError(spec.file.string() + ": " + e.msg);
  }
}

namespace {

struct Row {
  json assignment;
  std::vector<std::string> label;
  json reference = json::object();
};

// The size of the row set after `ax`, counted before it is built (a grid of 10 keys x 100 values once hung
// `sweep plan` instead of being refused): InputError above kMaxJobs jobs.
void check_growth(const SweepSpec& spec, const std::vector<Row>& rows, const Axis& ax) {
  const long double seeds = (long double)std::max<std::size_t>(1, spec.seeds.size());
  long double factor = 1;
  if (ax.kind == "variants") factor = (long double)ax.variants.size();
  else if (ax.kind == "zip") factor = (long double)ax.values[0].size();
  else
    for (const auto& v : ax.values) factor *= (long double)v.size();
  long double projected = 0;
  for (const auto& r : rows) projected += matches(r.assignment, ax.when) ? factor : 1;
  if (projected * seeds > (long double)kMaxJobs) {
    char count[64];
    std::snprintf(count, sizeof count, "%.4Lg", projected * seeds);
    throw InputError(spec.file.string() + ": axes: the sweep expands to " + count + " jobs (rows x seeds), more than the " +
                     std::to_string(kMaxJobs) + " a sweep may hold; split it into several specs");
  }
}

// The rows one axis makes of row r (r itself where the axis's `when` does not match it).
void apply_axis(const Axis& ax, const Row& r, std::vector<Row>& next) {
  if (!matches(r.assignment, ax.when)) {
    next.push_back(r);
  } else if (ax.kind == "variants") {
    for (const auto& v : ax.variants) {
      Row n = r;
      for (const auto& [k, val] : v.set.items()) n.assignment[k] = val;
      n.label.push_back(v.label);
      if (!v.reference.empty()) n.reference = v.reference;
      next.push_back(n);
    }
  } else if (ax.kind == "zip") {
    for (std::size_t i = 0; i < ax.values[0].size(); ++i) {
      Row n = r;
      std::string l;
      for (std::size_t k = 0; k < ax.keys.size(); ++k) {
        n.assignment[ax.keys[k]] = ax.values[k][i];
        l += (l.empty() ? "" : ", ") + ax.keys[k] + "=" + yaml_value(ax.values[k][i]);
      }
      n.label.push_back(l);
      next.push_back(n);
    }
  } else {  // grid: product over its keys, first key outermost
    std::vector<Row> acc{r};
    for (std::size_t k = 0; k < ax.keys.size(); ++k) {
      std::vector<Row> grown;
      for (const auto& a : acc)
        for (const auto& val : ax.values[k]) {
          Row n = a;
          n.assignment[ax.keys[k]] = val;
          n.label.push_back(ax.keys[k] + "=" + yaml_value(val));
          grown.push_back(n);
        }
      acc = std::move(grown);
    }
    next.insert(next.end(), acc.begin(), acc.end());
  }
}

// The jobs of one row: one per seed (a row that sets `seed` itself is one job with that seed).
void add_row_jobs(const SweepSpec& spec, const Row& r, int row_index, std::vector<Job>& jobs) {
  std::string label;
  for (const auto& l : r.label) label += (label.empty() ? "" : " / ") + l;
  if (label.empty()) label = "base";
  std::vector<std::int64_t> seeds = spec.seeds;
  if (r.assignment.contains("seed")) {
    if (!r.assignment["seed"].is_number_integer()) throw InputError(spec.file.string() + ": row '" + label + "': seed: expected an integer");
    seeds = {r.assignment["seed"].get<std::int64_t>()};
  }
  for (auto seed : seeds) {
    Job j;
    j.row = row_index;
    j.label = label;
    j.seed = seed;
    j.assignment = r.assignment;
    j.reference = r.reference;
    for (const auto& [k, v] : r.assignment.items())
      if (k != "seed") j.overrides.push_back(k + "=" + yaml_value(v));
    j.overrides.push_back("seed=" + std::to_string(seed));
    try {
      j.experiment = config::resolve_experiment(spec.base, j.overrides);
    } catch (const InputError& e) {
      throw InputError(spec.file.string() + ": row '" + label + "': " + e.what());
    }
    jobs.push_back(std::move(j));
  }
}

// The claims name rows of this sweep (report/claims.hpp); two jobs of one run (the same config and seed)
// would train once and be reported twice: a repeated axis value or a row that a later axis sets back to
// another row's values.
void check_jobs(const SweepSpec& spec, const std::vector<Job>& jobs) {
  if (jobs.empty()) throw InputError(spec.file.string() + ": the sweep expands to no jobs (everything excluded?)");
  std::vector<std::string> labels;
  for (const auto& j : jobs)
    if (labels.empty() || labels.back() != j.label) labels.push_back(j.label);
  try {
    report::parse_claims(spec.report, labels);
  } catch (const InputError& e) {
    throw InputError(spec.file.string() + ": " + e.what());
  }
  std::map<std::string, const Job*> by_run;
  for (const auto& j : jobs) {
    auto [it, fresh] = by_run.emplace(j.experiment.run_id, &j);
    if (!fresh)
      throw InputError(spec.file.string() + ": axes: rows '" + it->second->label + "' and '" + j.label + "' (seed " +
                       std::to_string(j.seed) + ") are the same run " + j.experiment.run_id.substr(0, 12) +
                       " (a repeated axis value, or axes that set the same keys to the same values)");
  }
}

}  // namespace

static std::vector<Job> expand_checked(const SweepSpec& spec) {
  std::vector<Row> rows{{spec.overrides, {}, json::object()}};
  for (const auto& ax : spec.axes) {
    check_growth(spec, rows, ax);
    std::vector<Row> next;
    for (const auto& r : rows) apply_axis(ax, r, next);
    rows = std::move(next);
  }
  std::vector<Job> jobs;
  int row_index = 0;
  for (const auto& r : rows) {
    bool excluded = false;
    for (const auto& e : spec.exclude) excluded = excluded || matches(r.assignment, e);
    if (excluded) continue;
    add_row_jobs(spec, r, row_index++, jobs);
  }
  check_jobs(spec, jobs);
  return jobs;
}

}  // namespace motionlab::sweep
