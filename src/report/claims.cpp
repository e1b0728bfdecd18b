#include "report/claims.hpp"
#include "core/strings.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "core/error.hpp"
#include "report/report.hpp"
#include "store/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::report {

int SweepClaims::count(const std::string& verdict) const {
  return int(std::count_if(claims.begin(), claims.end(), [&](const ClaimResult& c) {
    return c.verdict() == verdict || (verdict == "undecided" && c.verdict().rfind("undecided", 0) == 0);
  }));
}

namespace {

[[noreturn]] void bad(const std::string& where, const std::string& what) { throw InputError(where + ": " + what); }

std::string text_of(const json& c, const std::string& key, const std::string& where) {
  if (!c.contains(key)) bad(where + "." + key, "missing");
  if (!c[key].is_string() || c[key].get<std::string>().empty()) bad(where + "." + key, "expected a text");
  return c[key].get<std::string>();
}

std::string label_of(const json& c, const std::string& key, const std::string& where, const std::vector<std::string>& labels) {
  const std::string l = text_of(c, key, where);
  if (std::find(labels.begin(), labels.end(), l) == labels.end()) {
    std::string list;
    for (const auto& x : labels) list += (list.empty() ? "'" : ", '") + x + "'";
    bad(where + "." + key, "no row '" + l + "' in the sweep (rows: " + list + ")");
  }
  return l;
}

double number_of(const json& v, const std::string& where) {
  if (!v.is_number() || !std::isfinite(v.get<double>())) bad(where, "expected a number");
  return v.get<double>();
}

// One finished run of the sweep as the claims see it: its row, seed, metrics (the report's split, its
// newest result) and where the result comes from.
struct StoredRun {
  std::string label, run_id, version, cpu;
  std::int64_t seed = 0;
  int threads = 0;
  std::map<std::string, double> metrics;
  bool collapsed() const {
    const auto get = [&](const char* k) {
      auto it = metrics.find(k);
      return it == metrics.end() ? std::nan("") : it->second;
    };
    const double slow = get("slow.mean"), fast = get("fast.mean"), zs = get("zero_motion.slow"), zf = get("zero_motion.fast");
    return no_better_than_zero_motion(slow, fast, zs, zf);
  }
};

std::vector<StoredRun> stored_runs(store::Store& db, const std::string& sweep, const std::string& split) {
  sqlite3* h = db.handle();
  sqlite3_stmt* s = nullptr;
  db.prepare_sweep_results();  // each run at the version this sweep reads
  sqlite3_prepare_v2(h,
                     "SELECT w.label, w.run_id, w.seed, x.version, COALESCE(json_extract(x.provenance_json, '$.cpu.kind'), ''), "
                     "x.threads, m.name, m.value FROM sweep_results w "
                     "JOIN results x ON x.run_id = w.run_id AND x.version = w.version "
                     "JOIN metrics m ON m.run_id = w.run_id AND m.version = w.version AND m.split = ?2 "
                     "WHERE w.sweep = ?1 ORDER BY w.row, w.seed, w.run_id",
                     -1, &s, nullptr);
  sqlite3_bind_text(s, 1, sweep.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(s, 2, split.c_str(), -1, SQLITE_TRANSIENT);
  std::vector<StoredRun> out;
  const auto text = [&](int i) { return std::string(reinterpret_cast<const char*>(sqlite3_column_text(s, i))); };
  while (sqlite3_step(s) == SQLITE_ROW) {
    const std::string label = text(0), id = text(1);
    if (out.empty() || out.back().run_id != id || out.back().label != label) {
      StoredRun r;
      r.label = label, r.run_id = id, r.seed = sqlite3_column_int64(s, 2), r.version = text(3), r.cpu = text(4);
      r.threads = sqlite3_column_int(s, 5);
      out.push_back(r);
    }
    if (sqlite3_column_type(s, 7) != SQLITE_NULL) out.back().metrics[text(6)] = sqlite3_column_double(s, 7);
  }
  sqlite3_finalize(s);
  // A speed group without cells has no error (its mean is stored as 0): left out, not a perfect score.
  for (auto& r : out)
    for (const char* g : {"static", "slow", "fast", "static_far"})
      if (auto it = r.metrics.find(std::string(g) + ".count"); it != r.metrics.end() && it->second == 0)
        r.metrics.erase(std::string(g) + ".mean"), r.metrics.erase(std::string(g) + ".median");
  return out;
}

}  // namespace

std::vector<ClaimResult> parse_claims(const json& report, const std::vector<std::string>& labels) {
  std::vector<ClaimResult> out;
  if (!report.is_object() || !report.contains("claims")) return out;
  const json& cs = report["claims"];
  if (!cs.is_array()) bad("report.claims", "expected a list of claims");
  const auto kind_of = [](const json& v, const std::string& where) {
    if (!v.is_string() || (v != "paper" && v != "diagnostic" && v != "demo" && v != "old-data"))
      bad(where, "expected paper, diagnostic, demo or old-data");
    return v.get<std::string>();
  };
  const std::string sweep_kind = report.contains("claim_kind") ? kind_of(report["claim_kind"], "report.claim_kind") : "diagnostic";
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const std::string where = "report.claims[" + std::to_string(i) + "]";
    const json& c = cs[i];
    if (!c.is_object()) bad(where, "expected a mapping with claim, from, to and metric");
    for (const auto& [k, v] : c.items())
      if (k != "claim" && k != "from" && k != "to" && k != "metric" && k != "metrics" && k != "paper" && k != "expect" &&
          k != "kind" && k != "margin")
        bad(where + "." + k, "unknown key (expected one of: claim, expect, from, kind, margin, metric, metrics, paper, to)");
    ClaimResult base;
    base.kind = c.contains("kind") ? kind_of(c["kind"], where + ".kind") : sweep_kind;
    if (c.contains("margin")) {
      base.margin = number_of(c["margin"], where + ".margin");
      if (!(base.margin > 0 && base.margin < 1)) bad(where + ".margin", "expected a fraction in (0, 1), e.g. 0.1 for +-10 %");
    }
    base.text = text_of(c, "claim", where);
    base.from = label_of(c, "from", where, labels);
    base.to = label_of(c, "to", where, labels);
    if (base.from == base.to) bad(where + ".to", "the same row as from");
    std::vector<std::string> metrics;
    if (c.contains("metric") == c.contains("metrics")) bad(where + ".metric", "exactly one of metric, metrics");
    if (c.contains("metric")) {
      metrics.push_back(text_of(c, "metric", where));
    } else {
      if (!c["metrics"].is_array() || c["metrics"].empty()) bad(where + ".metrics", "expected a non-empty list of metric names");
      for (const auto& m : c["metrics"]) {
        if (!m.is_string() || m.get<std::string>().empty()) bad(where + ".metrics", "expected a non-empty list of metric names");
        metrics.push_back(m.get<std::string>());
      }
    }
    if (c.contains("paper")) {
      const json& p = c["paper"];
      if (metrics.size() != 1) bad(where + ".paper", "paper numbers need a single metric (use `expect` for several)");
      if (!p.is_object() || !p.contains("from") || !p.contains("to") || p.size() != 2)
        bad(where + ".paper", "expected {from: NUMBER, to: NUMBER}");
      base.has_paper = true;
      base.paper_from = number_of(p["from"], where + ".paper.from");
      base.paper_to = number_of(p["to"], where + ".paper.to");
      if (base.paper_from == base.paper_to) bad(where + ".paper", "the paper's two values are equal: no direction to test");
    }
    if (c.contains("expect")) {
      const json& e = c["expect"];
      if (!e.is_string() || (e != "lower" && e != "higher")) bad(where + ".expect", "expected lower or higher");
      base.expect = e == "lower" ? -1 : 1;
      if (base.has_paper && base.expect != (base.paper_to < base.paper_from ? -1 : 1))
        bad(where + ".expect", "disagrees with the paper's numbers");
    }
    for (const auto& m : metrics) {
      ClaimResult r = base;
      r.metric = m;
      out.push_back(r);
    }
  }
  return out;
}

namespace {

// The metrics the stored claims name, in order (a table with them as its columns), and static_far beside
// a static claim.
std::vector<std::string> claim_columns(const json& rep) {
  std::vector<std::string> columns;
  for (const auto& c : rep["claims"].is_array() ? rep["claims"] : json::array()) {
    if (!c.is_object()) continue;
    std::vector<json> names;
    if (c.contains("metric")) names.push_back(c["metric"]);
    if (c.contains("metrics") && c["metrics"].is_array()) names.insert(names.end(), c["metrics"].begin(), c["metrics"].end());
    for (const auto& m : names)
      if (m.is_string() && std::find(columns.begin(), columns.end(), m.get<std::string>()) == columns.end())
        columns.push_back(m.get<std::string>());
  }
  if (columns.empty()) columns.push_back("static.mean");  // malformed claims: parse_claims names the problem
  if (std::find(columns.begin(), columns.end(), "static.mean") != columns.end()) columns.push_back("static_far.mean");
  return columns;
}

// Each static claim gets a companion on the static error away from the objects' edges (static_far), a
// diagnostic with the paper's direction, where the runs have that metric: it tells which static claims
// concern the background and which the edge smear around moving objects.
void add_far_companions(std::vector<ClaimResult>& claims, const std::vector<StoredRun>& runs) {
  bool have_far = false;
  for (const auto& r : runs) have_far = have_far || r.metrics.count("static_far.mean");
  if (!have_far) return;
  std::vector<ClaimResult> with;
  for (const auto& c : claims) {
    with.push_back(c);
    if (c.metric != "static.mean") continue;
    ClaimResult far = c;
    far.metric = "static_far.mean";
    far.kind = "diagnostic";
    if (far.has_paper) far.expect = far.paper_to < far.paper_from ? -1 : 1;
    far.has_paper = false;
    with.push_back(far);
  }
  claims = std::move(with);
}

// The claim's paper numbers and direction: from the claim, else from the two rows' references (a static_far
// companion: the direction of the rows' static references). InputError when no direction is known.
void settle_direction(ClaimResult& c, const Table& t, const std::vector<std::string>& columns, const std::string& sweep) {
  auto row_of = [&](const std::string& label) -> const Row* {
    for (const auto& r : t.rows)
      if (r.label == label) return &r;
    return nullptr;
  };
  const auto k = std::size_t(std::find(columns.begin(), columns.end(), c.metric) - columns.begin());
  if (const Row* r = row_of(c.from)) c.a = r->cells[k], c.a_at_zero = r->at_zero_seeds;
  if (const Row* r = row_of(c.to)) c.b = r->cells[k], c.b_at_zero = r->at_zero_seeds;
  if (!c.has_paper && c.metric != "static_far.mean" && c.a.has_paper && c.b.has_paper && c.a.paper != c.b.paper) {
    c.has_paper = true;
    c.paper_from = c.a.paper;
    c.paper_to = c.b.paper;
  }
  if (c.has_paper) c.expect = c.paper_to < c.paper_from ? -1 : 1;
  if (c.expect == 0 && c.metric == "static_far.mean") {
    const auto k0 = std::size_t(std::find(columns.begin(), columns.end(), "static.mean") - columns.begin());
    const Row *ra = row_of(c.from), *rb = row_of(c.to);
    if (ra && rb && ra->cells[k0].has_paper && rb->cells[k0].has_paper && ra->cells[k0].paper != rb->cells[k0].paper)
      c.expect = rb->cells[k0].paper < ra->cells[k0].paper ? -1 : 1;
  }
  if (c.expect == 0)
    throw InputError("sweep " + sweep + ": claim '" + c.text + "' (" + c.metric +
                     "): the paper's direction is unknown (give `paper: {from, to}` or `expect: lower|higher`, or reference numbers in both rows)");
}

// The claim's runs: each row's per-seed values with what the mixed-runs rule compares.
ClaimData claim_data(ClaimResult& c, const std::vector<StoredRun>& runs) {
  ClaimData d;
  d.error_metric = !higher_is_better(c.metric);
  d.expect = c.expect, d.has_paper = c.has_paper, d.paper_from = c.paper_from, d.paper_to = c.paper_to, d.margin = c.margin;
  for (const auto& r : runs) {
    const auto m = r.metrics.find(c.metric);
    if (m == r.metrics.end() || (r.label != c.from && r.label != c.to)) continue;
    (r.label == c.from ? d.from : d.to).push_back({r.seed, m->second, r.collapsed(), r.version, r.threads, r.cpu});
    (r.label == c.from ? c.a_runs : c.b_runs).push_back(r.run_id);
  }
  std::sort(c.a_runs.begin(), c.a_runs.end());
  std::sort(c.b_runs.begin(), c.b_runs.end());
  return d;
}

// The claim's change recomputed on bootstrap draws of the split's scenes, from the tested runs' per-scene
// sums (the runs that moved, as the test takes them).
// `sums`: each run's per-scene sums read once for all the claims (a run serves several claims and metrics).
SceneNoise claim_scene_noise(store::Store& db, const ClaimResult& c, const std::vector<StoredRun>& runs, const std::string& split,
                             std::map<std::string, std::vector<store::SceneSumRow>>& sums) {
  const int group = scene_group_of(c.metric);
  if (group < 0 || !c.inf.testable) return {};
  std::vector<std::vector<store::SceneSumRow>> from, to;
  for (const auto& r : runs) {
    if ((r.label != c.from && r.label != c.to) || !r.metrics.count(c.metric) || r.collapsed()) continue;
    auto it = sums.find(r.run_id);
    if (it == sums.end()) it = sums.emplace(r.run_id, db.scene_sums(r.run_id, r.version, split)).first;
    if (it->second.empty()) return {};
    (r.label == c.from ? from : to).push_back(it->second);
  }
  return scene_noise_of_change(from, to, group, c.inf.log_scale);
}

}  // namespace

SweepClaims evaluate_claims(const fs::path& db_path, const std::string& sweep, const ClaimOptions& options) {
  if (!fs::exists(db_path)) throw InputError(db_path.string() + ": no results database");
  store::Store db(db_path);
  const json spec = db.sweep_spec(sweep);
  SweepClaims out;
  out.sweep = sweep;
  out.title = spec.value("title", sweep);
  const json rep = spec.value("report", json::object());
  if (!rep.contains("claims")) return out;
  // One table with the claims' metrics as its columns (every registered row is a row, pending ones too);
  // its row labels then check the stored claims. Its cells show mean +- std beside the verdicts.
  const std::vector<std::string> columns = claim_columns(rep);
  const Table t = build_table(db_path, sweep, "", columns);
  const std::vector<StoredRun> runs = stored_runs(db, sweep, t.split);
  std::vector<std::string> all_labels;
  for (const auto& r : t.rows) all_labels.push_back(r.label);
  try {
    out.claims = parse_claims(rep, all_labels);
  } catch (const InputError& e) {
    throw InputError("sweep " + sweep + " (as stored): " + e.what() + " (run `motionlab sweep collect SPEC` after editing it)");
  }
  add_far_companions(out.claims, runs);
  // A sweep run with --until-decided carries its plan of looks (sweep/runner.cpp).
  std::optional<SequentialPlan> plan;
  if (spec.contains("sequential") && spec["sequential"].contains("stages")) {
    out.sequential = true;
    out.stages = spec["sequential"]["stages"].get<std::vector<int>>();
    plan = obrien_fleming_plan(out.stages, kAlpha);
  }
  std::vector<Inference*> family;
  std::map<std::string, std::vector<store::SceneSumRow>> scene_sums;
  for (auto& c : out.claims) {
    settle_direction(c, t, columns, sweep);
    c.inf = infer(claim_data(c, runs), plan ? &*plan : nullptr);
    c.scene = claim_scene_noise(db, c, runs, t.split, scene_sums);
    family.push_back(&c.inf);
  }
  decide(family, options.allow_mixed);
  return out;
}

std::vector<store::ClaimRecord> claim_records(const SweepClaims& c) {
  std::vector<store::ClaimRecord> out;
  for (const ClaimResult& r : c.claims) {
    store::ClaimRecord x;
    x.claim = r.text;
    x.kind = r.kind;
    x.from = r.from;
    x.to = r.to;
    x.metric = r.metric;
    x.expect = r.expect < 0 ? "lower" : r.expect > 0 ? "higher" : "";
    if (r.has_paper) x.paper_from = r.paper_from, x.paper_to = r.paper_to;
    if (r.inf.has_paper_effect) x.paper_effect = r.inf.paper_effect;
    x.effect = r.inf.effect;
    x.effect_lo = r.inf.effect_lo;
    x.effect_hi = r.inf.effect_hi;
    x.p = r.inf.p;
    x.q = r.inf.q;
    x.q_tost = r.inf.q_tost;
    x.verdict = r.verdict();
    x.runs_from = r.inf.n_from;
    x.runs_to = r.inf.n_to;
    x.collapsed_from = r.inf.collapsed_from;
    x.collapsed_to = r.inf.collapsed_to;
    x.seeds_needed = r.inf.seeds_needed;
    x.mixed = join(r.inf.mixed, ", ");
    out.push_back(std::move(x));
  }
  return out;
}

}  // namespace motionlab::report
