#include "report/report.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/strings.hpp"
#include "report/claims.hpp"
#include "report/stats.hpp"
#include "report/text.hpp"
#include "store/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::report {

bool higher_is_better(const std::string& metric) { return metric.find("acc") != std::string::npos; }

double change_p(const Cell& from, const Cell& to, const std::string& metric, bool* log_scale) {
  const auto positive = [](const std::vector<double>& v) {
    return v.size() >= 2 && std::all_of(v.begin(), v.end(), [](double x) { return x > 0; });
  };
  if (log_scale) *log_scale = false;
  if (!higher_is_better(metric) && positive(from.values) && positive(to.values)) {
    const auto log_stats = [](const std::vector<double>& v) {
      double m = 0, ss = 0;
      for (double x : v) m += std::log(x);
      m /= double(v.size());
      for (double x : v) ss += (std::log(x) - m) * (std::log(x) - m);
      return std::pair<double, double>{m, std::sqrt(ss / double(v.size() - 1))};
    };
    const auto [mf, sf] = log_stats(from.values);
    const auto [mt, st] = log_stats(to.values);
    if (log_scale) *log_scale = true;
    return welch_t_test(mt, st, int(to.values.size()), mf, sf, int(from.values.size())).p;
  }
  return welch_t_test(to.mean, to.std, to.n, from.mean, from.std, from.n).p;
}

std::string num(double v, const std::string& metric) {
  char b[32];
  if (higher_is_better(metric)) std::snprintf(b, sizeof b, "%.1f%%", 100 * v);
  else std::snprintf(b, sizeof b, "%.4f", v);
  return b;
}

std::string pm(const Cell& c, const std::string& metric) {
  if (c.n == 0) return "-";
  std::string s = num(c.mean, metric);
  if (c.n > 1) {
    char b[32];
    if (higher_is_better(metric)) std::snprintf(b, sizeof b, " ± %.1f", 100 * c.std);
    else std::snprintf(b, sizeof b, " ± %.4f", c.std);
    s += b;
  }
  return s;
}


Table build_table(const fs::path& db_path, const std::string& sweep, const std::string& version,
                  const std::vector<std::string>& columns) {
  if (!fs::exists(db_path)) throw InputError(db_path.string() + ": no results database");
  store::Store db(db_path);
  const json spec = db.sweep_spec(sweep);
  Table t;
  t.sweep = sweep;
  t.title = spec.value("title", sweep);
  const json rep = spec.value("report", json::object());
  t.split = rep.value("split", "test");
  t.baseline = rep.value("baseline", "");
  if (!columns.empty()) t.columns = columns;
  else if (rep.contains("columns")) t.columns = rep["columns"].get<std::vector<std::string>>();
  else t.columns = {"static.mean", "slow.mean", "fast.mean"};
  if (rep.contains("notes")) {
    if (rep["notes"].is_array()) t.notes = rep["notes"].get<std::vector<std::string>>();
    else t.notes = {rep["notes"].get<std::string>()};
  }
  // References per row label, from the spec's variants.
  std::map<std::string, json> refs;
  for (const auto& ax : spec.value("axes", json::array()))
    for (const auto& v : ax.value("variants", json::array())) refs[v["label"].get<std::string>()] = v.value("reference", json::object());

  sqlite3* h = db.handle();
  sqlite3_stmt* s = nullptr;
  // Each run at the version this sweep reads (store.hpp sweep_results), or at the version asked for.
  db.prepare_sweep_results();
  sqlite3_prepare_v2(h,
                     "SELECT w.row, w.label, w.state, m.name, m.value, w.seed FROM sweep_results w "
                     "LEFT JOIN metrics m ON m.run_id = w.run_id AND m.split = ?2 AND m.version = COALESCE(NULLIF(?3, ''), w.version) "
                     "WHERE w.sweep = ?1 ORDER BY w.row, w.seed",
                     -1, &s, nullptr);
  sqlite3_bind_text(s, 1, sweep.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(s, 2, t.split.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(s, 3, version.c_str(), -1, SQLITE_TRANSIENT);
  std::vector<Observation> obs;
  struct Acc {
    std::string label;
    std::map<std::string, std::vector<double>> values;
  };
  std::map<int, Acc> rows;
  std::map<int, std::map<std::string, std::string>> states;  // row -> (run key -> state) counted below
  std::map<int, int> runs_per_row, done_per_row;
  // One row per (run, metric): count runs by distinct (row, state) entries through metric rows.
  std::map<int, std::map<std::string, bool>> seen;
  while (sqlite3_step(s) == SQLITE_ROW) {
    const int row = sqlite3_column_int(s, 0);
    auto& a = rows[row];
    a.label = reinterpret_cast<const char*>(sqlite3_column_text(s, 1));
    if (sqlite3_column_type(s, 3) != SQLITE_NULL) {
      const std::string name = reinterpret_cast<const char*>(sqlite3_column_text(s, 3));
      const double value = sqlite3_column_double(s, 4);
      a.values[name].push_back(value);
      // Per run, for the factorial analysis of a grid sweep.
      const std::int64_t seed = sqlite3_column_int64(s, 5);
      if (obs.empty() || obs.back().label != a.label || obs.back().seed != seed) obs.push_back({a.label, seed, {}});
      obs.back().values[name] = value;
    }
  }
  sqlite3_finalize(s);
  // Beside the static mean, the static error away from the objects' edges (eval/metrics.hpp static_far),
  // wherever the runs have it and the columns were not given on the command line.
  if (columns.empty()) {
    const auto st = std::find(t.columns.begin(), t.columns.end(), "static.mean");
    bool have = false;
    for (const auto& [row, a] : rows) have = have || a.values.count("static_far.mean");
    if (have && st != t.columns.end() && std::find(t.columns.begin(), t.columns.end(), "static_far.mean") == t.columns.end())
      t.columns.insert(st + 1, "static_far.mean");
  }
  // The CPU kind of each result the table shows (the run's newest, or the given version's).
  sqlite3_prepare_v2(h, "SELECT COALESCE(json_extract(x.provenance_json, '$.cpu.kind'), ''), COUNT(*) FROM sweep_results w "
                        "JOIN results x ON x.run_id = w.run_id AND x.version = COALESCE(NULLIF(?2, ''), w.version) "
                        "WHERE w.sweep = ?1 GROUP BY 1", -1, &s, nullptr);
  sqlite3_bind_text(s, 1, sweep.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(s, 2, version.c_str(), -1, SQLITE_TRANSIENT);
  while (sqlite3_step(s) == SQLITE_ROW)
    t.cpu_kinds[reinterpret_cast<const char*>(sqlite3_column_text(s, 0))] += sqlite3_column_int(s, 1);
  sqlite3_finalize(s);
  // The recipe's deviations from the paper, from the done runs' configs: the L1 start (loss.penalty_warmup_epochs).
  sqlite3_prepare_v2(h, "SELECT COALESCE(json_extract(r.config_json, '$.loss.penalty_warmup_epochs'), 0) AS n, w.label, MIN(w.row) "
                        "FROM sweep_results w JOIN runs r ON r.run_id = w.run_id WHERE w.sweep = ?1 AND w.version IS NOT NULL "
                        "GROUP BY n, w.label ORDER BY n, MIN(w.row)", -1, &s, nullptr);
  sqlite3_bind_text(s, 1, sweep.c_str(), -1, SQLITE_TRANSIENT);
  std::map<int, std::vector<std::string>> warmup;  // epochs -> row labels
  std::size_t labels_done = 0;
  while (sqlite3_step(s) == SQLITE_ROW) {
    warmup[sqlite3_column_int(s, 0)].push_back(reinterpret_cast<const char*>(sqlite3_column_text(s, 1)));
    ++labels_done;
  }
  sqlite3_finalize(s);
  for (const auto& [n, labels] : warmup) {
    if (n <= 0) continue;
    std::string d = "its first " + std::to_string(n) + " epoch" + (n == 1 ? "" : "s") +
                    " on the L1 penalty before the configured one (loss.penalty_warmup_epochs, a start off zero motion)";
    if (labels.size() < labels_done) {
      d += " in rows ";
      for (std::size_t i = 0; i < labels.size(); ++i) d += (i ? ", " : "") + labels[i];
    }
    t.deviations.push_back(d);
  }
  // The evaluation noise of the table's runs (median per group).
  {
    std::map<std::string, std::vector<double>> noise;
    for (const auto& o : obs)
      for (const char* g : {"static", "static_far", "slow", "fast", "scenes"})
        if (auto it = o.values.find(std::string("eval_noise.") + g); it != o.values.end()) noise[g].push_back(it->second);
    for (auto& [g, v] : noise) {
      std::sort(v.begin(), v.end());
      const double med = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
      if (g == "scenes") t.eval_scenes = int(std::lround(med));
      else t.eval_noise[g] = med;
    }
  }
  sqlite3_prepare_v2(h, "SELECT w.row, COUNT(*), SUM(EXISTS (SELECT 1 FROM results x WHERE x.run_id = w.run_id AND "
                        "x.version = COALESCE(NULLIF(?2, ''), w.version))) FROM sweep_results w "
                        "WHERE w.sweep = ?1 GROUP BY w.row", -1, &s, nullptr);
  sqlite3_bind_text(s, 1, sweep.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(s, 2, version.c_str(), -1, SQLITE_TRANSIENT);
  while (sqlite3_step(s) == SQLITE_ROW) {
    runs_per_row[sqlite3_column_int(s, 0)] = sqlite3_column_int(s, 1);
    done_per_row[sqlite3_column_int(s, 0)] = sqlite3_column_int(s, 2);
  }
  sqlite3_finalize(s);

  for (const auto& [row, a] : rows) {
    Row r;
    r.label = a.label;
    r.runs = runs_per_row[row];
    r.done = done_per_row[row];
    const json ref = refs.count(a.label) ? refs[a.label] : json::object();
    for (const auto& col : t.columns) {
      Cell c;
      auto it = a.values.find(col);
      if (it != a.values.end() && !it->second.empty()) {
        const auto& v = it->second;
        c.values = v;
        c.n = int(v.size());
        for (double x : v) c.mean += x;
        c.mean /= double(c.n);
        if (c.n > 1) {
          double ss = 0;
          for (double x : v) ss += (x - c.mean) * (x - c.mean);
          c.std = std::sqrt(ss / double(c.n - 1));
        }
      }
      const std::string short_key = col.substr(0, col.find(".mean"));
      if (ref.contains(col)) c.has_paper = true, c.paper = ref[col].get<double>();
      else if (ref.contains(short_key)) c.has_paper = true, c.paper = ref[short_key].get<double>();
      r.cells.push_back(c);
    }
    t.rows.push_back(r);
  }
  for (const auto& o : obs) {
    const auto get = [&](const char* k) {
      auto it = o.values.find(k);
      return it == o.values.end() ? std::numeric_limits<double>::quiet_NaN() : it->second;
    };
    const double slow = get("slow.mean"), fast = get("fast.mean"), zs = get("zero_motion.slow"), zf = get("zero_motion.fast");
    if (!no_better_than_zero_motion(slow, fast, zs, zf)) continue;
    for (auto& r : t.rows)
      if (r.label == o.label) r.at_zero_seeds.push_back(o.seed);
  }
  t.factorial = factorial_effects(spec, obs, t.columns);
  // Calibration rows: `zero_motion` scores a prediction of no motion on the same cells (eval/metrics.hpp
  // records it with every evaluation; the mean over the done runs, which share the test cells).
  for (const auto& cal : rep.value("calibration", json::array())) {
    if (cal != "zero_motion") continue;
    Row r;
    r.label = "Zero motion (no prediction)";
    r.calibration = true;
    std::map<std::string, std::vector<double>> zero;
    for (const auto& o : obs)
      for (const char* g : {"static", "slow", "fast"}) {
        auto it = o.values.find(std::string("zero_motion.") + g);
        if (it != o.values.end()) zero[std::string(g) + ".mean"].push_back(it->second);
      }
    for (const auto& col : t.columns) {
      Cell c;
      auto it = zero.find(col);
      if (it != zero.end() && !it->second.empty()) {
        c.n = 1;
        for (double x : it->second) c.mean += x;
        c.mean /= double(it->second.size());
      }
      r.cells.push_back(c);
    }
    t.rows.push_back(r);
  }

  // Relative change to the baseline row (errors only) and the best value per column.
  const Row* base = nullptr;
  for (const auto& r : t.rows)
    if (r.label == t.baseline) base = &r;
  if (!t.baseline.empty() && !base) t.notes.push_back("baseline row '" + t.baseline + "' has no results yet");
  for (std::size_t k = 0; k < t.columns.size(); ++k) {
    const bool hib = higher_is_better(t.columns[k]);
    int best = -1;
    for (std::size_t i = 0; i < t.rows.size(); ++i) {
      Cell& c = t.rows[i].cells[k];
      if (c.n == 0) continue;
      if (t.rows[i].calibration) {  // a reference, not a contender: its change to the baseline but never "best"
        if (base && base->cells[k].n > 0 && !hib && base->cells[k].mean > 0)
          c.has_delta = true, c.delta = (c.mean - base->cells[k].mean) / base->cells[k].mean;
        continue;
      }
      if (base && &t.rows[i] != base && base->cells[k].n > 0 && !hib && base->cells[k].mean > 0) {
        c.has_delta = true;
        c.delta = (c.mean - base->cells[k].mean) / base->cells[k].mean;
        if (c.n >= 2 && base->cells[k].n >= 2) {
          c.has_p = true;
          c.p = change_p(base->cells[k], c, t.columns[k]);
        }
      }
      if (best < 0 || (hib ? c.mean > t.rows[std::size_t(best)].cells[k].mean : c.mean < t.rows[std::size_t(best)].cells[k].mean))
        best = int(i);
    }
    if (best >= 0) t.rows[std::size_t(best)].cells[k].best = true;
  }
  return t;
}

std::vector<fs::path> write_reports(const fs::path& db_path, const std::string& sweep, const std::vector<std::string>& formats,
                                    const fs::path& out, const std::string& gnuplot, bool allow_mixed) {
  for (const auto& f : formats)
    if (f != "md" && f != "tex" && f != "html") throw InputError("--format: unknown format '" + f + "' (md, tex, html)");
  std::vector<std::string> names;
  if (sweep.empty()) {
    if (!fs::exists(db_path)) throw InputError(db_path.string() + ": no results database");
    store::Store db(db_path);
    names = db.sweeps();
    if (names.empty()) throw InputError(db_path.string() + ": no sweeps recorded yet");
  } else {
    names = {sweep};
  }
  // A sweep name becomes file names under --out: one that breaks the name rule (a store written before
  // the rule, or by hand) is refused before anything is written.
  for (const auto& n : names) check_name(sweep.empty() ? db_path.string() + ": sweep" : "--sweep", n);
  // Every table first: a sweep that does not exist writes nothing (not even the folder).
  std::vector<Table> tables;
  std::vector<SweepClaims> claims;
  for (const auto& n : names) {
    tables.push_back(build_table(db_path, n));
    claims.push_back(evaluate_claims(db_path, n, ClaimOptions{allow_mixed}));
    tables.back().claims_markdown = render_claims_markdown(claims.back(), false);
  }
  // The claims as decided here, into the store's table `claims` (for pandas and SQL; docs/results.md).
  {
    store::Store db(db_path);
    for (const auto& c : claims) db.replace_claims(c.sweep, claim_records(c));
  }
  std::vector<fs::path> written;
  fs::create_directories(out);
  // Every sweep rendered: the scoreboard of the claims of all of them.
  const bool any_claims = std::any_of(claims.begin(), claims.end(), [](const SweepClaims& c) { return !c.claims.empty(); });
  if (sweep.empty() && any_claims && std::find(formats.begin(), formats.end(), "md") != formats.end()) {
    write_file_atomic(out / "paper.md", render_scoreboard(claims, ClaimOptions{allow_mixed}));
    written.push_back(out / "paper.md");
  }
  for (Table& t : tables) {
    const std::string& n = t.sweep;
    if (!gnuplot.empty()) t.figures = render_figures(db_path, t, out, gnuplot);
    for (const auto& f : formats) {
      const fs::path p = out / (n + "." + f);
      write_file_atomic(p, f == "md" ? render_markdown(t) : f == "tex" ? render_latex(t) : render_html(t));
      written.push_back(p);
    }
    for (const auto& f : t.figures) written.push_back(out / f.png);
  }
  return written;
}

}  // namespace motionlab::report
