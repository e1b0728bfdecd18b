// The store's wide view for analysis tools (`results`): one row per sweep, run and split, the config keys
// that vary between the store's runs and every metric as columns. SQLite cannot pivot by itself, so the
// view is written anew from the store's contents after every import (and by `results export`); it uses no
// function of motionlab's own, so pandas, R and the sqlite3 shell read it as it is.
#include <algorithm>
#include <map>
#include <ostream>
#include <set>

#include "core/error.hpp"
#include "core/strings.hpp"
#include "store/stmt.hpp"
#include "store/store.hpp"

namespace motionlab::store {

using detail::Stmt;
using nlohmann::json;

namespace {

std::string quote_id(const std::string& s) {
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::string quote_text(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("''") : std::string(1, c);
  return out + "'";
}

// Dotted key -> value of every leaf of a canonical config (lists are one value).
void flatten(const json& j, const std::string& prefix, std::map<std::string, std::string>& out) {
  for (const auto& [k, v] : j.items()) {
    const std::string key = prefix.empty() ? k : prefix + "." + k;
    if (v.is_object()) flatten(v, key, out);
    else out[key] = v.dump();
  }
}

}  // namespace

std::vector<std::string> Store::varying_config_keys() {
  std::vector<std::map<std::string, std::string>> configs;
  Stmt s(db_, "SELECT config_json FROM runs WHERE run_id IN (SELECT run_id FROM metrics)");
  while (s.step()) {
    configs.emplace_back();
    try {
      flatten(json::parse(s.text(0)), "", configs.back());
    } catch (const json::exception&) {
      configs.pop_back();  // a config the store did not write: left out of the columns
    }
  }
  std::map<std::string, std::set<std::string>> values;
  for (const auto& c : configs)
    for (const auto& [k, v] : c) values[k].insert(v);
  std::vector<std::string> keys;
  for (const auto& [k, vals] : values) {
    if (k == "seed") continue;  // a column of its own
    std::size_t present = 0;
    for (const auto& c : configs) present += c.count(k);
    if (vals.size() > 1 || present < configs.size()) keys.push_back(k);  // absent somewhere: at its default there
  }
  return keys;
}

void Store::refresh_results_view() {
  std::vector<std::string> metrics;
  {
    Stmt s(db_, "SELECT DISTINCT name FROM metrics ORDER BY name");
    while (s.step()) metrics.push_back(s.text(0));
  }
  const auto keys = varying_config_keys();
  std::string sql =
      "CREATE VIEW results_wide AS SELECT sr.sweep AS sweep, sr.row AS row, sr.label AS label, sr.seed AS seed, "
      "r.run_id AS run_id, r.state AS state, m.version AS version, m.split AS split";
  std::set<std::string> taken = {"sweep", "row", "label", "seed", "run_id", "state", "version", "split"};
  for (const auto& k : keys) {
    if (!taken.insert(k).second) continue;
    sql += ", json_extract(r.config_json, " + quote_text("$." + k) + ") AS " + quote_id(k);
  }
  for (const auto& name : metrics) {
    if (!taken.insert(name).second) continue;
    sql += ", MAX(CASE WHEN m.name = " + quote_text(name) + " THEN m.value END) AS " + quote_id(name);
  }
  // Each sweep's runs at the version it reads (its pin, store.hpp pin_version), else at their newest.
  std::string version = "r.version";
  if (has_pins_table())
    version = "COALESCE((SELECT p.version FROM sweep_versions p WHERE p.sweep = sr.sweep AND p.run_id = sr.run_id AND "
              "EXISTS (SELECT 1 FROM results x WHERE x.run_id = p.run_id AND x.version = p.version)), r.version)";
  sql += " FROM sweep_runs sr JOIN runs r ON r.run_id = sr.run_id JOIN metrics m ON m.run_id = r.run_id AND m.version = " + version +
         " GROUP BY sr.sweep, r.run_id, m.split";
  // Most imports add no metric name and no varying key: the view stands as it is, and no write is needed.
  {
    Stmt cur(db_, "SELECT sql FROM sqlite_master WHERE type = 'view' AND name = 'results_wide'");
    if (cur.step() && cur.text(0) == sql) return;
  }
  transaction([&] {
    exec("DROP VIEW IF EXISTS results_wide");
    exec(sql);
  });
}

namespace {

std::string csv_field(const std::string& v) {
  if (v.find_first_of(",\"\n\r") == std::string::npos) return v;
  std::string out = "\"";
  for (char c : v) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

namespace {

// The rows of a query as CSV (a header line) or JSON lines; the row count.
std::size_t write_rows(Stmt& s, std::ostream& out, const std::string& format) {
  std::vector<std::string> names;
  std::size_t rows = 0;
  while (s.step()) {
    const int n = s.columns();
    if (names.empty()) {
      for (int c = 0; c < n; ++c) names.push_back(s.column_name(c));
      if (format == "csv") {
        for (int c = 0; c < n; ++c) out << (c ? "," : "") << csv_field(names[std::size_t(c)]);
        out << "\n";
      }
    }
    if (format == "csv") {
      for (int c = 0; c < n; ++c) out << (c ? "," : "") << (s.is_null(c) ? std::string() : csv_field(s.text(c)));
      out << "\n";
    } else {
      json row = json::object();
      for (int c = 0; c < n; ++c) {
        const std::string& key = names[std::size_t(c)];
        if (s.is_null(c)) row[key] = nullptr;
        else if (s.is_integer(c)) row[key] = s.integer64(c);
        else if (s.is_real(c)) row[key] = s.real(c);
        else {
          // json_extract returns a list (a config key like train.milestones) as its JSON text.
          const std::string t = s.text(c);
          row[key] = t;
          if (!t.empty() && t.front() == '[') {
            try {
              row[key] = json::parse(t);
            } catch (const json::exception&) {
            }
          }
        }
      }
      out << row.dump() << "\n";
    }
    ++rows;
  }
  return rows;
}

}  // namespace

void Store::check_export_args(const std::string& format, const std::string& sweep) {
  if (format != "csv" && format != "jsonl") throw InputError("--format: expected csv or jsonl, got '" + format + "'");
  if (!sweep.empty() && !find_sweep_spec(sweep)) {
    const auto names = sweeps();
    throw InputError(path_.string() + ": no sweep '" + sweep + "'" +
                     (names.empty() ? std::string(" (no sweeps recorded yet)") : " (sweeps: " + join(names, ", ") + ")"));
  }
}

std::size_t Store::export_results(std::ostream& out, const std::string& format, const std::string& sweep,
                                  const std::string& split) {
  check_export_args(format, sweep);
  refresh_results_view();
  Stmt s(db_, "SELECT * FROM results_wide WHERE (?1 = '' OR sweep = ?1) AND (?2 = '' OR split = ?2) ORDER BY sweep, row, seed, split");
  s.bind(1, sweep).bind(2, split);
  return write_rows(s, out, format);
}

namespace {

// The claims of each sweep as its last report decided them (one row per claim and metric; the verdicts of
// docs/statistics.md, with q-values within the sweep). Created on first use, not by a migration
// (store.hpp, kSchemaVersion).
const char* const kClaimsTable = R"(
CREATE TABLE IF NOT EXISTS claims (sweep TEXT NOT NULL, ord INTEGER NOT NULL, claim TEXT NOT NULL, kind TEXT NOT NULL,
  from_row TEXT NOT NULL, to_row TEXT NOT NULL, metric TEXT NOT NULL, expect TEXT, paper_from REAL, paper_to REAL,
  paper_effect REAL, effect REAL, effect_lo REAL, effect_hi REAL, p REAL, q REAL, q_tost REAL, verdict TEXT NOT NULL,
  runs_from INTEGER, runs_to INTEGER, collapsed_from INTEGER, collapsed_to INTEGER, seeds_needed INTEGER, mixed TEXT,
  decided REAL NOT NULL, PRIMARY KEY (sweep, ord)))";

}  // namespace

void Store::replace_claims(const std::string& sweep, const std::vector<ClaimRecord>& claims) {
  const double now = now_seconds();
  transaction([&] {
    exec(kClaimsTable);
    Stmt del(db_, "DELETE FROM claims WHERE sweep = ?1");
    del.bind(1, sweep);
    del.step();
    for (std::size_t i = 0; i < claims.size(); ++i) {
      const ClaimRecord& c = claims[i];
      Stmt ins(db_, "INSERT INTO claims VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18, "
                    "?19, ?20, ?21, ?22, ?23, ?24, ?25)");
      ins.bind(1, sweep).bind(2, int(i)).bind(3, c.claim).bind(4, c.kind).bind(5, c.from).bind(6, c.to).bind(7, c.metric);
      if (c.expect.empty()) ins.bind_null(8);
      else ins.bind(8, c.expect);
      int k = 9;
      for (const auto& v : {c.paper_from, c.paper_to, c.paper_effect}) {
        if (v) ins.bind(k, *v);
        else ins.bind_null(k);
        ++k;
      }
      ins.bind(12, c.effect).bind(13, c.effect_lo).bind(14, c.effect_hi).bind(15, c.p).bind(16, c.q).bind(17, c.q_tost);
      ins.bind(18, c.verdict).bind(19, c.runs_from).bind(20, c.runs_to).bind(21, c.collapsed_from).bind(22, c.collapsed_to);
      ins.bind(23, c.seeds_needed);
      if (c.mixed.empty()) ins.bind_null(24);
      else ins.bind(24, c.mixed);
      ins.bind(25, now);
      ins.step();
    }
  });
}

namespace {

const char* const kPinsTable =
    "CREATE TABLE IF NOT EXISTS sweep_versions (sweep TEXT NOT NULL, run_id TEXT NOT NULL, version TEXT NOT NULL, "
    "PRIMARY KEY (sweep, run_id))";

}  // namespace

bool Store::has_pins_table() {
  Stmt t(db_, "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'sweep_versions'");
  return t.step();
}

void Store::pin_version(const std::string& sweep, const std::string& run_id, const std::string& version) {
  transaction([&] {
    exec(kPinsTable);
    Stmt(db_, "INSERT INTO sweep_versions(sweep, run_id, version) VALUES (?1, ?2, ?3) "
              "ON CONFLICT(sweep, run_id) DO UPDATE SET version = ?3")
        .bind(1, sweep).bind(2, run_id).bind(3, version).step();
  });
}

std::map<std::string, std::string> Store::pinned_versions(const std::string& sweep) {
  std::map<std::string, std::string> out;
  if (!has_pins_table()) return out;
  Stmt s(db_, "SELECT run_id, version FROM sweep_versions WHERE sweep = ?1");
  s.bind(1, sweep);
  while (s.step()) out[s.text(0)] = s.text(1);
  return out;
}

void Store::prepare_sweep_results() {
  const int pins = has_pins_table() ? 1 : 0;
  if (pins == sweep_results_pins_) return;
  std::string version = "CASE WHEN r.state = 'done' THEN r.version END";
  if (pins)
    version = "COALESCE((SELECT p.version FROM main.sweep_versions p WHERE p.sweep = w.sweep AND p.run_id = w.run_id AND "
              "EXISTS (SELECT 1 FROM main.results x WHERE x.run_id = p.run_id AND x.version = p.version)), " + version + ")";
  // A TEMP view: nothing is written into the store's file (a report reads beside a running sweep).
  exec("DROP VIEW IF EXISTS temp.sweep_results");
  exec("CREATE TEMP VIEW sweep_results AS SELECT w.sweep AS sweep, w.run_id AS run_id, w.row AS row, w.label AS label, "
       "w.seed AS seed, r.state AS state, " + version + " AS version FROM main.sweep_runs w JOIN main.runs r ON r.run_id = w.run_id");
  sweep_results_pins_ = pins;
}

json Store::manifest() {
  const auto names = sweeps();
  json list = json::array();
  for (const auto& name : names) {
    const json spec = sweep_spec(name);
    json entry = {{"name", name}, {"file", spec.value("file", "")}};
    if (spec.contains("sequential") && !spec["sequential"].is_null()) entry["sequential"] = spec["sequential"];
    json pins = json::object();  // the pins of the sweep's rows now (a row the spec dropped keeps none)
    if (has_pins_table()) {
      Stmt s(db_, "SELECT p.run_id, p.version FROM sweep_versions p JOIN sweep_runs w ON w.sweep = p.sweep AND "
                  "w.run_id = p.run_id WHERE p.sweep = ?1 ORDER BY p.run_id");
      s.bind(1, name);
      while (s.step()) pins[s.text(0)] = s.text(1);
    }
    entry["pins"] = pins;
    list.push_back(entry);
  }
  return {{"format", "motionlab-sweeps"}, {"version", 1}, {"sweeps", list}};
}

std::vector<SceneSumRow> Store::scene_sums(const std::string& run_id, const std::string& version, const std::string& split) {
  std::vector<SceneSumRow> out;
  {
    Stmt t(db_, "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'scene_sums'");
    if (!t.step()) return out;
  }
  Stmt s(db_, "SELECT scene, sum_static, sum_slow, sum_fast, sum_static_far, n_static, n_slow, n_fast, n_static_far "
              "FROM scene_sums WHERE run_id = ?1 AND version = ?2 AND split = ?3 ORDER BY scene");
  s.bind(1, run_id).bind(2, version).bind(3, split);
  while (s.step()) {
    SceneSumRow r;
    r.scene = s.integer64(0);
    for (int k = 0; k < 4; ++k) r.sum[k] = s.real(1 + k), r.count[k] = s.real(5 + k);
    out.push_back(r);
  }
  return out;
}

std::size_t Store::export_claims(std::ostream& out, const std::string& format, const std::string& sweep) {
  check_export_args(format, sweep);
  {
    Stmt t(db_, "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'claims'");
    if (!t.step()) return 0;
  }
  Stmt s(db_, "SELECT * FROM claims WHERE (?1 = '' OR sweep = ?1) ORDER BY sweep, ord");
  s.bind(1, sweep);
  return write_rows(s, out, format);
}

}  // namespace motionlab::store
