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

namespace {

std::string header_of(const std::string& c) {
  static const std::map<std::string, std::string> names{
      {"static.mean", "Static mean"}, {"static.median", "Static median"}, {"slow.mean", "Slow mean"},
      {"slow.median", "Slow median"}, {"fast.mean", "Fast mean"},         {"fast.median", "Fast median"},
      {"bg_acc", "BG acc"},           {"fg_acc", "FG acc"},               {"overall_acc", "Overall acc"},
      {"static_far.mean", "Static >1 m from motion"}, {"static_far.median", "Static median >1 m from motion"},
      {"static_bg", "Static from BG cells"}, {"static_fg", "Static from still objects"},
      {"static_bg_near_moving", "Static from BG cells near moving objects"},
      {"oracle_fgbg.static", "Static, GT FG/BG"}, {"oracle_fgbg.slow", "Slow, GT FG/BG"},
      {"oracle_fgbg.fast", "Fast, GT FG/BG"}, {"no_zeroing.static", "Static, no BG zeroing"},
      {"no_zeroing.slow", "Slow, no BG zeroing"}, {"no_zeroing.fast", "Fast, no BG zeroing"},
      {"presegnet.bg_acc", "PreSegNet BG acc (val)"}, {"presegnet.fg_acc", "PreSegNet FG acc (val)"},
      {"presegnet.overall_acc", "PreSegNet overall acc (val)"}};
  auto it = names.find(c);
  return it == names.end() ? c : it->second;
}

std::string delta(const Cell& c) {
  if (!c.has_delta) return "";
  char b[32];
  std::snprintf(b, sizeof b, c.has_p && !(c.p < kSignificance) ? " (%+.0f%%, n.s.)" : " (%+.0f%%)", 100 * c.delta);
  std::string s = b;
  const auto pos = s.find('-');
  if (pos != std::string::npos) s.replace(pos, 1, "\u2212");
  return s;
}

std::string paper_num(const Cell& c, const std::string& metric) { return c.has_paper ? num(c.paper, metric) : "-"; }

}  // namespace

std::string at_zero_note(const Table& t) {
  std::string rows;
  for (const auto& r : t.rows) {
    if (r.at_zero_seeds.empty()) continue;
    rows += rows.empty() ? "" : "; ";
    rows += r.label + ": seed" + (r.at_zero_seeds.size() > 1 ? "s " : " ");
    for (std::size_t i = 0; i < r.at_zero_seeds.size(); ++i) rows += (i ? ", " : "") + std::to_string(r.at_zero_seeds[i]);
  }
  if (rows.empty()) return "";
  char pct[16];
  std::snprintf(pct, sizeof pct, "%.0f", 100 * kAtZeroMotion);
  return std::string("Runs no better than zero motion (slow and fast errors both at least ") + pct +
         " % of the zero predictor's on the same cells): " + rows + ".";
}

std::string recipe_note(const Table& t) {
  if (t.deviations.empty()) return "";
  std::string out = "Recipe: deviates from the paper's in ";
  for (std::size_t i = 0; i < t.deviations.size(); ++i) out += (i ? "; " : "") + t.deviations[i];
  return out + ".";
}

std::string eval_noise_note(const Table& t) {
  if (t.eval_noise.empty()) return "";
  std::string out = "Evaluation noise (the relative std of each mean over a bootstrap of the " + std::to_string(t.eval_scenes) +
                    " " + t.split + " scenes; median run):";
  bool first = true;
  for (const char* g : {"static", "static_far", "slow", "fast"}) {
    auto it = t.eval_noise.find(g);
    if (it == t.eval_noise.end()) continue;
    char v[32];
    std::snprintf(v, sizeof v, "%.1f %%", 100 * it->second);
    out += std::string(first ? " " : ", ") + (std::string(g) == "static_far" ? "static >1 m from motion" : g) + " " + v;
    first = false;
  }
  return out + ".";
}

std::string cpu_note(const Table& t) {
  int recorded = 0, unrecorded = 0;
  for (const auto& [kind, n] : t.cpu_kinds) (kind.empty() ? unrecorded : recorded) += n;
  if (recorded == 0) return "";
  if (t.cpu_kinds.size() == 1) return "CPU: " + t.cpu_kinds.begin()->first + " (every run).";
  std::string list;
  for (const auto& [kind, n] : t.cpu_kinds)
    list += (list.empty() ? "" : ", ") + (kind.empty() ? std::string("not recorded") : kind) + " (" + std::to_string(n) + " run" +
            (n == 1 ? "" : "s") + ")";
  return "CPUs mixed: " + list +
         ". Results of two CPU kinds differ by about the seed noise, so a change between rows of different kinds may be the machine's.";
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
  sqlite3_prepare_v2(h,
                     "SELECT w.row, w.label, r.state, m.name, m.value, w.seed FROM sweep_runs w JOIN runs r ON r.run_id = w.run_id "
                     "LEFT JOIN metrics m ON m.run_id = w.run_id AND m.split = ?2 AND "
                     "((?3 = '' AND r.state = 'done' AND m.version = r.version) OR (?3 != '' AND m.version = ?3)) "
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
  sqlite3_prepare_v2(h, "SELECT COALESCE(json_extract(x.provenance_json, '$.cpu.kind'), ''), COUNT(*) FROM sweep_runs w "
                        "JOIN runs r ON r.run_id = w.run_id JOIN results x ON x.run_id = r.run_id AND "
                        "x.version = CASE WHEN ?2 = '' THEN r.version ELSE ?2 END "
                        "WHERE w.sweep = ?1 AND (?2 != '' OR r.state = 'done') GROUP BY 1", -1, &s, nullptr);
  sqlite3_bind_text(s, 1, sweep.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(s, 2, version.c_str(), -1, SQLITE_TRANSIENT);
  while (sqlite3_step(s) == SQLITE_ROW)
    t.cpu_kinds[reinterpret_cast<const char*>(sqlite3_column_text(s, 0))] += sqlite3_column_int(s, 1);
  sqlite3_finalize(s);
  // The recipe's deviations from the paper, from the done runs' configs: the L1 start (loss.penalty_warmup_epochs).
  sqlite3_prepare_v2(h, "SELECT COALESCE(json_extract(r.config_json, '$.loss.penalty_warmup_epochs'), 0) AS n, w.label, MIN(w.row) "
                        "FROM sweep_runs w JOIN runs r ON r.run_id = w.run_id WHERE w.sweep = ?1 AND r.state = 'done' "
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
  sqlite3_prepare_v2(h, "SELECT w.row, COUNT(*), SUM(CASE WHEN ?2 = '' THEN r.state = 'done' ELSE EXISTS (SELECT 1 FROM results x "
                        "WHERE x.run_id = r.run_id AND x.version = ?2) END) FROM sweep_runs w JOIN runs r ON r.run_id = w.run_id "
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

std::string render_markdown(const Table& t) {
  std::ostringstream o;
  o << "# " << t.title << "\n\n";
  o << "Split: " << t.split << ". Mean ± std over seeds (n runs); errors in metres at 1 s; the paper's value beside each; "
    << "relative change to the baseline row in brackets (n.s.: not significant, Welch's t-test over the seeds on the logarithms of the errors, p >= 0.05); "
    << "best value per column in bold.\n\n";
  if (const std::string r = recipe_note(t); !r.empty()) o << r << "\n\n";
  if (const std::string e = eval_noise_note(t); !e.empty()) o << e << "\n\n";
  o << "| Row | n |";
  for (const auto& c : t.columns) o << " " << header_of(c) << " | paper |";
  o << "\n|---|---|";
  for (std::size_t i = 0; i < t.columns.size(); ++i) o << "---|---|";
  o << "\n";
  for (const auto& r : t.rows) {
    o << "| " << r.label << " | " << (r.calibration ? std::string("-") : std::to_string(r.done) + "/" + std::to_string(r.runs)) << " |";
    for (std::size_t k = 0; k < t.columns.size(); ++k) {
      const Cell& c = r.cells[k];
      const std::string v = pm(c, t.columns[k]) + delta(c);
      o << " " << (c.best ? "**" + v + "**" : v) << " | " << paper_num(c, t.columns[k]) << " |";
    }
    o << "\n";
  }
  if (const std::string z = at_zero_note(t); !z.empty()) o << "\n" << z << "\n";
  if (const std::string c = cpu_note(t); !c.empty()) o << "\n" << c << "\n";
  if (t.factorial) o << render_factorial_markdown(*t.factorial, t.columns);
  o << t.claims_markdown;
  for (const auto& n : t.notes) o << "\n> " << n << "\n";
  if (!t.figures.empty()) {
    o << "\n## Figures\n";
    for (const auto& f : t.figures) o << "\n" << f.title << "\n\n![" << f.name << "](" << f.png.generic_string() << ")\n";
  }
  return o.str();
}

std::string render_latex(const Table& t) {
  std::ostringstream o;
  o << "% " << t.title << " (motionlab report; split " << t.split << ")\n";
  if (const std::string r = recipe_note(t); !r.empty()) o << "% " << r << "\n";
  if (const std::string e = eval_noise_note(t); !e.empty()) o << "% " << e << "\n";
  o << "\\begin{table}[t]\n\\centering\n\\small\n\\begin{tabular}{l r";
  for (std::size_t i = 0; i < t.columns.size(); ++i) o << " r r";
  o << "}\n\\toprule\nRow & $n$";
  for (const auto& c : t.columns) o << " & " << tex_escape(header_of(c)) << " & paper";
  o << " \\\\\n\\midrule\n";
  for (const auto& r : t.rows) {
    o << tex_escape(r.label) << " & " << r.done << "/" << r.runs;
    for (std::size_t k = 0; k < t.columns.size(); ++k) {
      const Cell& c = r.cells[k];
      std::string v = pm(c, t.columns[k]);
      auto p = v.find("±");
      if (p != std::string::npos) v.replace(p, std::string("±").size(), "$\\pm$");
      std::string d = delta(c);
      p = d.find("\u2212");
      if (p != std::string::npos) d.replace(p, std::string("\u2212").size(), "$-$");
      v = tex_escape(v + d);
      o << " & " << (c.best ? "\\textbf{" + v + "}" : v) << " & " << tex_escape(paper_num(c, t.columns[k]));
    }
    o << " \\\\\n";
  }
  o << "\\bottomrule\n\\end{tabular}\n\\caption{" << tex_escape(t.title)
    << ". Mean $\\pm$ std over seeds; relative change to the baseline in brackets (n.s.: not significant, Welch's "
       "$t$-test over the seeds on the logarithms of the errors, $p \\geq 0.05$); best in bold.}\n\\end{table}\n";
  if (t.factorial) o << render_factorial_latex(*t.factorial, t.columns);
  return o.str();
}

std::string render_html(const Table& t) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>" << html_escape(t.title) << "</title>\n<style>"
    << "body{font-family:sans-serif;margin:2em;color:#222}table{border-collapse:collapse}th,td{padding:4px 10px;"
    << "border-bottom:1px solid #ccc;text-align:right}th:first-child,td:first-child{text-align:left}.paper{color:#777}"
    << ".best{font-weight:bold}.chart{margin-top:2em}</style></head><body>\n";
  o << "<h1>" << html_escape(t.title) << "</h1>\n<p>Split: " << html_escape(t.split)
    << ". Mean &plusmn; std over seeds; errors in metres at 1 s; paper values in grey; relative change to the baseline "
       "in brackets (n.s.: not significant, Welch's t-test over the seeds on the logarithms of the errors, p &ge; 0.05); best per column in bold.</p>\n";
  if (const std::string r = recipe_note(t); !r.empty()) o << "<p>" << html_escape(r) << "</p>\n";
  if (const std::string e = eval_noise_note(t); !e.empty()) o << "<p>" << html_escape(e) << "</p>\n";
  o << "<table><tr><th>Row</th><th>n</th>";
  for (const auto& c : t.columns) o << "<th>" << html_escape(header_of(c)) << "</th><th class=\"paper\">paper</th>";
  o << "</tr>\n";
  for (const auto& r : t.rows) {
    o << "<tr><td>" << html_escape(r.label) << "</td><td>" << r.done << "/" << r.runs << "</td>";
    for (std::size_t k = 0; k < t.columns.size(); ++k) {
      const Cell& c = r.cells[k];
      o << "<td" << (c.best ? " class=\"best\"" : "") << ">" << html_escape(pm(c, t.columns[k]) + delta(c)) << "</td><td class=\"paper\">"
        << html_escape(paper_num(c, t.columns[k])) << "</td>";
    }
    o << "</tr>\n";
  }
  o << "</table>\n";
  if (const std::string z = at_zero_note(t); !z.empty()) o << "<p>" << html_escape(z) << "</p>\n";
  if (const std::string c = cpu_note(t); !c.empty()) o << "<p>" << html_escape(c) << "</p>\n";
  if (t.factorial) o << render_factorial_html(*t.factorial, t.columns);
  // One bar chart per column: ours (blue, with a std error bar) and the paper (grey).
  for (std::size_t k = 0; k < t.columns.size(); ++k) {
    double vmax = 0;
    for (const auto& r : t.rows) vmax = std::max({vmax, r.cells[k].mean + r.cells[k].std, r.cells[k].has_paper ? r.cells[k].paper : 0.0});
    if (vmax <= 0) continue;
    const int bar_h = 18, left = 260, width = 420;
    const int height = int(t.rows.size()) * (2 * bar_h + 8) + 30;
    o << "<div class=\"chart\"><h3>" << html_escape(header_of(t.columns[k])) << "</h3>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\""
      << left + width + 80 << "\" height=\"" << height << "\">\n";
    int y = 10;
    for (const auto& r : t.rows) {
      const Cell& c = r.cells[k];
      o << "<text x=\"0\" y=\"" << y + bar_h << "\" font-size=\"12\">" << html_escape(r.label) << "</text>\n";
      if (c.n > 0) {
        const double w = width * c.mean / vmax, e = width * c.std / vmax;
        o << "<rect x=\"" << left << "\" y=\"" << y << "\" width=\"" << w << "\" height=\"" << bar_h << "\" fill=\"#4878a8\"/>\n";
        if (c.n > 1)
          o << "<line x1=\"" << left + w - e << "\" x2=\"" << left + w + e << "\" y1=\"" << y + bar_h / 2 << "\" y2=\"" << y + bar_h / 2
            << "\" stroke=\"#000\"/>\n";
        o << "<text x=\"" << left + w + e + 4 << "\" y=\"" << y + bar_h - 4 << "\" font-size=\"11\">" << html_escape(num(c.mean, t.columns[k]))
          << "</text>\n";
      }
      y += bar_h + 2;
      if (c.has_paper) {
        const double w = width * c.paper / vmax;
        o << "<rect x=\"" << left << "\" y=\"" << y << "\" width=\"" << w << "\" height=\"" << bar_h << "\" fill=\"#bbbbbb\"/>\n";
        o << "<text x=\"" << left + w + 4 << "\" y=\"" << y + bar_h - 4 << "\" font-size=\"11\" fill=\"#777\">paper "
          << html_escape(num(c.paper, t.columns[k])) << "</text>\n";
      }
      y += bar_h + 6;
    }
    o << "</svg></div>\n";
  }
  for (const auto& n : t.notes) o << "<p><em>" << html_escape(n) << "</em></p>\n";
  if (!t.figures.empty()) {
    o << "<h2>Figures</h2>\n";
    for (const auto& f : t.figures) {
      o << "<div class=\"figure\"><h3>" << html_escape(f.title) << "</h3>\n";
      if (!f.png_base64.empty()) o << "<img alt=\"" << html_escape(f.name) << "\" src=\"data:image/png;base64," << f.png_base64 << "\">";
      else o << f.svg;
      o << "</div>\n";
    }
  }
  o << "</body></html>\n";
  return o.str();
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
