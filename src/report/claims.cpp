#include "report/claims.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <sstream>

#include "core/error.hpp"
#include "report/report.hpp"
#include "report/stats.hpp"
#include "store/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::report {

int SweepClaims::count(const std::string& verdict) const {
  return int(std::count_if(claims.begin(), claims.end(), [&](const ClaimResult& c) { return c.verdict == verdict; }));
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

// "0.0231" / "93.1%", with a sign when asked.
std::string change_text(double delta, bool relative, const std::string& metric) {
  char b[40];
  if (relative) std::snprintf(b, sizeof b, "%+.0f%%", 100 * delta);
  else if (higher_is_better(metric)) std::snprintf(b, sizeof b, "%+.1f pt", 100 * delta);
  else std::snprintf(b, sizeof b, "%+.4f", delta);
  std::string s = b;
  if (s[0] == '-') s.replace(0, 1, "\u2212");
  return s;
}

// The relative change for errors (as the paper's tables quote them), the absolute one in points for
// accuracies and wherever the `from` value is 0.
bool relative_change(const std::string& metric, double from) { return !higher_is_better(metric) && from != 0; }

std::string p_of(double p) {
  char b[24];
  if (p < 0.001) std::snprintf(b, sizeof b, "%.1e", p);
  else std::snprintf(b, sizeof b, "%.3f", p);
  return b;
}

// "0.012 (raw 0.065)" for a test on the log scale, "0.012" otherwise.
std::string p_text(const ClaimResult& c) {
  if (!c.has_p) return "-";
  return c.log_scale ? p_of(c.p) + " (raw " + p_of(c.p_raw) + ")" : p_of(c.p);
}

// Natural order: "table2" before "table10".
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t ie = i, je = j;
      while (ie < a.size() && std::isdigit(static_cast<unsigned char>(a[ie]))) ++ie;
      while (je < b.size() && std::isdigit(static_cast<unsigned char>(b[je]))) ++je;
      const std::string na = a.substr(i, ie - i), nb = b.substr(j, je - j);
      if (na.size() != nb.size()) return na.size() < nb.size();
      if (na != nb) return na < nb;
      i = ie, j = je;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i, ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

}  // namespace

std::vector<ClaimResult> parse_claims(const json& report, const std::vector<std::string>& labels) {
  std::vector<ClaimResult> out;
  if (!report.is_object() || !report.contains("claims")) return out;
  const json& cs = report["claims"];
  if (!cs.is_array()) bad("report.claims", "expected a list of claims");
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const std::string where = "report.claims[" + std::to_string(i) + "]";
    const json& c = cs[i];
    if (!c.is_object()) bad(where, "expected a mapping with claim, from, to and metric");
    for (const auto& [k, v] : c.items())
      if (k != "claim" && k != "from" && k != "to" && k != "metric" && k != "metrics" && k != "paper" && k != "expect")
        bad(where + "." + k, "unknown key (expected one of: claim, expect, from, metric, metrics, paper, to)");
    ClaimResult base;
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

SweepClaims evaluate_claims(const fs::path& db_path, const std::string& sweep) {
  if (!fs::exists(db_path)) throw InputError(db_path.string() + ": no results database");
  json spec;
  {
    store::Store db(db_path);
    spec = db.sweep_spec(sweep);
  }
  SweepClaims out;
  out.sweep = sweep;
  out.title = spec.value("title", sweep);
  const json rep = spec.value("report", json::object());
  if (!rep.contains("claims")) return out;
  // One table with the claims' metrics as its columns (every registered row is a row, pending ones too);
  // its row labels then check the stored claims.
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
  if (columns.empty()) columns.push_back("static.mean");  // malformed claims: parse_claims below names the problem
  const Table t = build_table(db_path, sweep, "", columns);
  std::vector<std::string> all_labels;
  for (const auto& r : t.rows) all_labels.push_back(r.label);
  try {
    out.claims = parse_claims(rep, all_labels);
  } catch (const InputError& e) {
    throw InputError("sweep " + sweep + " (as stored): " + e.what() + " (run `motionlab sweep collect SPEC` after editing it)");
  }
  auto row_of = [&](const std::string& label) -> const Row* {
    for (const auto& r : t.rows)
      if (r.label == label) return &r;
    return nullptr;
  };
  for (auto& c : out.claims) {
    const auto k = std::size_t(std::find(columns.begin(), columns.end(), c.metric) - columns.begin());
    if (const Row* r = row_of(c.from)) c.a = r->cells[k], c.a_at_zero = r->at_zero_seeds;
    if (const Row* r = row_of(c.to)) c.b = r->cells[k], c.b_at_zero = r->at_zero_seeds;
    if (!c.has_paper && c.a.has_paper && c.b.has_paper && c.a.paper != c.b.paper) {
      c.has_paper = true;
      c.paper_from = c.a.paper;
      c.paper_to = c.b.paper;
    }
    if (c.has_paper) c.expect = c.paper_to < c.paper_from ? -1 : 1;
    if (c.expect == 0)
      throw InputError("sweep " + sweep + ": claim '" + c.text + "' (" + c.metric +
                       "): the paper's direction is unknown (give `paper: {from, to}` or `expect: lower|higher`, or reference numbers in both rows)");
    if (c.a.n > 0 && c.b.n > 0) {
      c.has_delta = true;
      c.delta = relative_change(c.metric, c.a.mean) ? (c.b.mean - c.a.mean) / c.a.mean : c.b.mean - c.a.mean;
    }
    if (c.a.n >= 2 && c.b.n >= 2) {
      c.has_p = true;
      c.p_raw = welch_t_test(c.b.mean, c.b.std, c.b.n, c.a.mean, c.a.std, c.a.n).p;
      c.p = change_p(c.a, c.b, c.metric, &c.log_scale);
    }
    if (!c.has_p) c.verdict = "pending";
    else if (!(c.p < kSignificance)) c.verdict = "not significant";
    else c.verdict = (c.b.mean - c.a.mean) * c.expect > 0 ? "reproduced" : "reversed";
  }
  return out;
}

std::string render_claims_markdown(const SweepClaims& s, bool heading) {
  std::ostringstream o;
  if (s.claims.empty()) return "";
  if (heading) o << "## " << s.title << "\n\n";
  else o << "\n## Claims\n\n";
  o << "Sweep `" << s.sweep << "`: " << s.claims.size() << " claims, " << s.count("reproduced") << " reproduced, "
    << s.count("not significant") << " not significant, " << s.count("reversed") << " reversed, " << s.count("pending")
    << " pending.";
  std::vector<std::string> shown;
  for (const auto& c : s.claims)
    if (c.verdict == "reproduced") {
      const std::string t = c.text + " (" + c.metric + ")";
      shown.push_back(t);
    }
  if (!shown.empty()) {
    o << " Shown with p < 0.05:";
    for (std::size_t i = 0; i < shown.size(); ++i) o << (i ? "; " : " ") << shown[i];
    o << ".";
  } else if (s.count("pending") < int(s.claims.size())) {
    o << " None of them shows with p < 0.05.";
  }
  o << "\n\n| Claim | Metric | From | To | Paper | This benchmark | Change | p | Verdict |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& c : s.claims) {
    std::string paper;
    if (c.has_paper)
      paper = num(c.paper_from, c.metric) + " \u2192 " + num(c.paper_to, c.metric) + " (" +
              change_text(relative_change(c.metric, c.paper_from) ? (c.paper_to - c.paper_from) / c.paper_from : c.paper_to - c.paper_from,
                          relative_change(c.metric, c.paper_from), c.metric) + ")";
    else paper = c.expect < 0 ? "lower" : "higher";
    const auto n_text = [](const Cell& x, const std::vector<std::int64_t>& zero) {
      std::string t = "(n " + std::to_string(x.n);
      if (!zero.empty()) {
        t += zero.size() > 1 ? "; seeds " : "; seed ";
        for (std::size_t i = 0; i < zero.size(); ++i) t += (i ? ", " : "") + std::to_string(zero[i]);
        t += " no better than zero motion";
      }
      return t + ")";
    };
    const std::string ours = pm(c.a, c.metric) + " " + n_text(c.a, c.a_at_zero) + " \u2192 " + pm(c.b, c.metric) + " " +
                             n_text(c.b, c.b_at_zero);
    const std::string change = c.has_delta ? change_text(c.delta, relative_change(c.metric, c.a.mean), c.metric) : "-";
    const std::string verdict = c.verdict == "reproduced" || c.verdict == "reversed" ? "**" + c.verdict + "**" : c.verdict;
    o << "| " << c.text << " | " << c.metric << " | " << c.from << " | " << c.to << " | " << paper << " | " << ours << " | "
      << change << " | " << p_text(c) << " | " << verdict << " |\n";
  }
  return o.str();
}

std::string render_scoreboard(const std::vector<SweepClaims>& all) {
  std::vector<const SweepClaims*> order;
  for (const auto& s : all)
    if (!s.claims.empty()) order.push_back(&s);
  std::sort(order.begin(), order.end(), [](const SweepClaims* a, const SweepClaims* b) { return natural_less(a->sweep, b->sweep); });
  int n = 0, rep = 0, ns = 0, rev = 0, pen = 0;
  for (const auto* s : order) {
    n += int(s->claims.size());
    rep += s->count("reproduced");
    ns += s->count("not significant");
    rev += s->count("reversed");
    pen += s->count("pending");
  }
  std::ostringstream o;
  o << "# The paper's claims on this benchmark\n\n"
    << "Every row-to-row comparison that a sweep spec lists under `report.claims`, tested on the results store "
       "(`motionlab report` renders this file; each sweep's own report has the full table). The paper's change comes "
       "from its tables; this benchmark's is mean \u00b1 std over seeds (n runs) of the two rows. Verdict: "
       "**reproduced** = the paper's direction with Welch's p < 0.05 over the seeds; **reversed** = the opposite "
       "direction with p < 0.05; not significant = p >= 0.05; pending = a row with fewer than two seeds done. "
       "Errors are relative changes, tested by Welch's t-test on the logarithms of the per-seed values (the ratio "
       "of the two rows; an error's seed noise grows with its mean), with the raw-scale p beside it; accuracies "
       "are absolute changes in points, tested on the values. A seed \"no better than zero motion\" has slow and fast errors "
       "both at least 90 % of a prediction of no motion on the same cells: it learned nothing of the moving objects (it "
       "may still move the static world), which makes its row bimodal and its mean a poor summary.\n\n";
  o << "**" << n << " claims: " << rep << " reproduced, " << ns << " not significant, " << rev << " reversed, " << pen
    << " pending.**\n\n| Sweep | Claims | Reproduced | Not significant | Reversed | Pending |\n|---|---|---|---|---|---|\n";
  for (const auto* s : order)
    o << "| " << s->title << " (`" << s->sweep << "`) | " << s->claims.size() << " | " << s->count("reproduced") << " | "
      << s->count("not significant") << " | " << s->count("reversed") << " | " << s->count("pending") << " |\n";
  for (const auto* s : order) o << "\n" << render_claims_markdown(*s, true);
  return o.str();
}

}  // namespace motionlab::report
