// Markdown of the claims: a sweep's own table and the scoreboard of every sweep (report/paper.md).
#include <algorithm>
#include <cctype>
#include <cmath>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "eval/metrics.hpp"
#include "report/claims.hpp"

namespace motionlab::report {

namespace {

std::string minus(std::string s) {
  if (!s.empty() && s[0] == '-') s.replace(0, 1, "\u2212");
  return s;
}

std::string fmt(const char* f, double v) {
  char b[48];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

// An error's change as a ratio - 1 in percent, an accuracy's as a difference in points.
std::string change_of(double effect, bool error_metric) {
  return error_metric ? minus(fmt("%+.0f%%", 100 * (effect - 1))) : minus(fmt("%+.1f pt", 100 * effect));
}

std::string interval_of(const Inference& x) {
  return change_of(x.effect, x.log_scale) + " [" + change_of(x.effect_lo, x.log_scale) + ", " + change_of(x.effect_hi, x.log_scale) + "]";
}

std::string p_of(double p) { return p < 0.001 ? fmt("%.1e", p) : fmt("%.3f", p); }

std::string paper_text(const ClaimResult& c) {
  if (!c.has_paper) return c.expect < 0 ? "lower" : "higher";
  std::string s = num(c.paper_from, c.metric) + " \u2192 " + num(c.paper_to, c.metric);
  if (c.inf.has_paper_effect) s += " (" + change_of(c.inf.paper_effect, !higher_is_better(c.metric)) + ")";
  return s;
}

std::string ours_text(const ClaimResult& c) {
  const auto one = [&](const Cell& x) { return pm(x, c.metric) + " (n " + std::to_string(x.n) + ")"; };
  return one(c.a) + " \u2192 " + one(c.b);
}

std::string collapse_text(const ClaimResult& c) {
  const Inference& x = c.inf;
  std::string s = std::to_string(x.collapsed_from) + "/" + std::to_string(x.n_from) + " \u2192 " + std::to_string(x.collapsed_to) + "/" +
                  std::to_string(x.n_to);
  if (x.collapsed_from + x.collapsed_to > 0) s += " (Fisher p " + fmt("%.2f", x.collapse_p) + ")";
  return s;
}

std::string test_text(const ClaimResult& c, bool sequential) {
  const Inference& x = c.inf;
  if (!x.testable) return "-";
  std::string s = x.diff.paired ? "paired" : "Welch";
  s += x.log_scale ? ", log" : "";
  if (sequential) s += ", " + std::to_string(x.looks) + (x.looks == 1 ? " look" : " looks");
  if (x.used_from < x.n_from || x.used_to < x.n_to)
    s += ", " + std::to_string(x.used_from) + " \u2192 " + std::to_string(x.used_to) + " moved";
  return s;
}

std::string verdict_text(const ClaimResult& c) {
  const Inference& x = c.inf;
  if (!c.duplicate_of.empty()) return "same comparison as " + c.duplicate_of;
  const std::string& v = x.verdict;
  if (v == "reproduced" || v == "reversed" || v == "equivalent") return "**" + v + "**";
  if (v == "pending") return v;
  if (v == "undecided (collapsed)")
    return "undecided (collapsed: fewer than two runs moved in a row; " + std::to_string(x.collapsed_from) + "/" + std::to_string(x.n_from) +
           " → " + std::to_string(x.collapsed_to) + "/" + std::to_string(x.n_to) + ")";
  std::string why;
  if (v == "undecided (mixed runs)") {
    std::string m;
    for (const auto& k : x.mixed) m += (m.empty() ? "" : ", ") + k;
    why = "mixed " + m + "; " + x.verdict_if_allowed + " if allowed; ";
  }
  const std::string mde = x.log_scale ? fmt("%.0f %%", 100 * x.mde) : fmt("%.1f pt", 100 * x.mde);
  const auto seeds = [](int n) { return n > 1000 ? std::string("over 1000") : std::to_string(n); };
  const std::string target = x.has_paper_effect ? "the paper's effect" : "the margin";
  return "undecided (" + why + "detects \u2265 " + mde + "; seeds per row for 80 % power: " + seeds(x.seeds_needed) + " at " + target +
         ", " + seeds(x.seeds_needed_seen) + " at the effect seen here)";
}

std::string table_of(const std::vector<const ClaimResult*>& claims, bool sequential) {
  std::ostringstream o;
  o << "| Claim | Metric | From | To | Paper | This benchmark | Collapsed | Change [95 % CI] | Of the paper's | Test | p | q | Verdict |\n"
       "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto* cp : claims) {
    const ClaimResult& c = *cp;
    const Inference& x = c.inf;
    const bool t = x.testable;
    const std::string share = t && x.has_paper_effect && x.effect_share != 0 ? minus(fmt("%.2f\u00d7", x.effect_share)) : "-";
    o << "| " << c.text << " | " << c.metric << " | " << c.from << " | " << c.to << " | " << paper_text(c) << " | " << ours_text(c)
      << " | " << collapse_text(c) << " | " << (t ? interval_of(x) : "-") << " | " << share << " | " << test_text(c, sequential)
      << " | " << (t ? p_of(x.p) : "-") << " | " << (t && c.duplicate_of.empty() ? p_of(x.q) : "-") << " | " << verdict_text(c)
      << " |\n";
  }
  return o.str();
}

// The evaluation's noise of the changes against the seeds' (scene_noise.hpp), per metric: the median over
// the claims of sd(change over scene draws) / the seeds' standard error of the change. "" where no claim has
// per-scene sums.
std::string scene_noise_text(const std::vector<const ClaimResult*>& claims) {
  std::map<std::string, std::vector<double>> ratio;
  std::size_t scenes = 0;
  for (const auto* c : claims) {
    if (!c->scene.present || !c->inf.testable || !(c->inf.diff.se > 0)) continue;
    const std::string m = c->metric.substr(0, c->metric.find('.'));
    ratio[m].push_back(c->scene.sd / c->inf.diff.se);
    scenes = c->scene.scenes;
  }
  if (ratio.empty()) return "";
  std::ostringstream o;
  o << "Evaluation noise of the changes (docs/statistics.md): each change recomputed on 1,000 bootstrap draws of the split's "
    << scenes << " scenes, the same draw for both rows' runs; its standard deviation over the draws divided by the seeds' "
                 "standard error of the change, median [range] over the claims:";
  bool first = true;
  for (const char* m : {"static", "static_far", "slow", "fast"}) {
    auto it = ratio.find(m);
    if (it == ratio.end()) continue;
    const auto& v = it->second;
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    o << (first ? " " : "; ") << m << " " << fmt("%.2f", eval::median_of(v)) << " [" << fmt("%.2f", *lo) << ", " << fmt("%.2f", *hi)
      << "] (" << v.size() << (v.size() == 1 ? " claim)" : " claims)");
    first = false;
  }
  o << ". At 0.25 or less the test split adds little to what the seeds leave open; at 1 as much again.";
  return o.str();
}

struct Counts {
  int n = 0, reproduced = 0, reversed = 0, equivalent = 0, undecided = 0, mixed = 0, pending = 0;
  void add(const ClaimResult& c) {
    if (!c.duplicate_of.empty()) return;
    ++n;
    const std::string& v = c.verdict();
    reproduced += v == "reproduced", reversed += v == "reversed", equivalent += v == "equivalent", pending += v == "pending";
    undecided += v.rfind("undecided", 0) == 0;
    mixed += v == "undecided (mixed runs)";
  }
  std::string text() const {
    return std::to_string(reproduced) + " reproduced, " + std::to_string(reversed) + " reversed, " + std::to_string(equivalent) +
           " equivalent, " + std::to_string(undecided) + " undecided (" + std::to_string(mixed) + " of them mixed runs), " +
           std::to_string(pending) + " pending";
  }
};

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

const char* const kVerdictsText =
    "Verdicts (docs/statistics.md): **reproduced** = the paper's direction with q < 0.05; **reversed** = the other "
    "direction with q < 0.05; **equivalent** = within the margin (default \u00b110 %) by two one-sided tests, q < 0.05; "
    "undecided = none of these, with the smallest change the seeds detect at 80 % power and the seeds per row that "
    "power would need at the paper's effect; undecided (mixed runs) = the two rows' runs come from several code versions, "
    "thread counts or CPU kinds (`motionlab report --allow-mixed` decides them anyway; the verdict they would get is "
    "shown); pending = a row with fewer than two runs to test. Errors: the change is the ratio of the geometric means "
    "of the two rows, tested on the logarithms of the per-seed errors, each floored at 1 mm; accuracies: the difference "
    "in points, tested on the values. Paired by seed where both rows have the same seeds, one code version, one thread "
    "count and one CPU kind; Welch otherwise. A run \"collapsed\" is no better than zero motion (slow and fast errors "
    "both at least 90 % of a prediction of no motion on the same cells); its row's count is compared by Fisher's exact "
    "test and an error claim is tested on the runs that moved. \"Of the paper's\": the effect here as a multiple of "
    "the paper's (on the scale of the test; 1\u00d7 = as large, negative = the other way). q: Benjamini-Hochberg "
    "adjusted p.";

}  // namespace

std::string render_claims_markdown(const SweepClaims& s, bool heading) {
  if (s.claims.empty()) return "";
  std::ostringstream o;
  if (heading) o << "## " << s.title << "\n\n";
  else o << "\n## Claims\n\n";
  Counts n;
  std::vector<const ClaimResult*> all;
  for (const auto& c : s.claims) n.add(c), all.push_back(&c);
  o << "Sweep `" << s.sweep << "`: " << s.claims.size() << " claims: " << n.text() << ".";
  if (!heading) o << " q-values over this sweep's claims. " << kVerdictsText;
  if (s.sequential) {
    std::string st;
    for (int k : s.stages) st += (st.empty() ? "" : ", ") + std::to_string(k);
    o << " Run with `--until-decided`: looks at " << st
      << " seeds per row, each judged at its O'Brien-Fleming-type alpha increment (p shown: the sequential p).";
  }
  o << "\n\n" << table_of(all, s.sequential);
  if (const std::string e = scene_noise_text(all); !e.empty()) o << "\n" << e << "\n";
  return o.str();
}

std::string render_scoreboard(std::vector<SweepClaims> all, const ClaimOptions& options) {
  std::sort(all.begin(), all.end(), [](const SweepClaims& a, const SweepClaims& b) { return natural_less(a.sweep, b.sweep); });
  const std::vector<std::pair<std::string, std::string>> kinds{
      {"paper", "The paper's own claims (its Tables 1, 2, 6, 7, 8 and 9)"},
      {"diagnostic", "Diagnostics: this project's hypotheses about its own benchmark"},
      {"demo", "Demo sweeps"},
      {"old-data", "The first benchmark (40 scenes, the paper's start, bf16; docs/old-data/): its claims, on record"}};
  // One comparison, one count: a claim over the same runs and metric as an earlier one (the paper's own
  // first) is shown with a pointer and takes no part in the q-values.
  std::set<std::tuple<std::string, std::vector<std::string>, std::vector<std::string>>> seen_keys;
  std::map<std::tuple<std::string, std::vector<std::string>, std::vector<std::string>>, std::string> first;
  std::map<std::string, Counts> counts;
  for (const auto& [kind, title] : kinds) {
    std::vector<Inference*> family;
    for (auto& s : all)
      for (auto& c : s.claims) {
        if (c.kind != kind) continue;
        c.duplicate_of.clear();
        if (!c.a_runs.empty() && !c.b_runs.empty()) {
          const auto key = std::make_tuple(c.metric, c.a_runs, c.b_runs);
          if (auto it = first.find(key); it != first.end()) {
            c.duplicate_of = it->second;
            continue;
          }
          first[key] = "`" + s.sweep + "`: " + c.text + " (" + c.metric + ")";
        }
        family.push_back(&c.inf);
      }
    decide(family, options.allow_mixed);
    for (const auto& s : all)
      for (const auto& c : s.claims)
        if (c.kind == kind) counts[kind].add(c);
  }
  std::ostringstream o;
  o << "# The paper's claims on this benchmark\n\n"
    << "Every row-to-row comparison that a sweep spec lists under `report.claims`, decided on the results store "
       "(`motionlab report` renders this file; each sweep's own report has its claims with q-values over that sweep). "
       "Here the q-values run over each kind of claim across sweeps: the paper's own claims, this project's diagnostics, "
       "the demo; a comparison of the same runs and metric is counted once. The paper's change comes from its tables; "
       "this benchmark's is mean \u00b1 std over seeds (n runs) of the two rows. "
    << kVerdictsText << "\n\n";
  for (const auto& [kind, title] : kinds)
    if (counts[kind].n > 0) o << "**" << title << ": " << counts[kind].n << " comparisons: " << counts[kind].text() << ".**\n\n";
  o << "| Sweep | Kind | Claims | Reproduced | Reversed | Equivalent | Undecided (mixed runs) | Pending |\n|---|---|---|---|---|---|---|---|\n";
  for (const auto& [kind, title] : kinds)
    for (const auto& s : all) {
      Counts n;
      int shown = 0;
      for (const auto& c : s.claims)
        if (c.kind == kind) n.add(c), ++shown;
      if (!shown) continue;
      o << "| " << s.title << " (`" << s.sweep << "`) | " << kind << " | " << n.n << (shown > n.n ? " (+" + std::to_string(shown - n.n) + " repeated)" : "")
        << " | " << n.reproduced << " | " << n.reversed << " | " << n.equivalent << " | " << n.undecided << " (" << n.mixed << ") | "
        << n.pending << " |\n";
    }
  for (const auto& kt : kinds) {
    const std::string& kind = kt.first;
    const std::string& title = kt.second;
    if (counts[kind].n == 0 && std::none_of(all.begin(), all.end(), [&](const SweepClaims& s) {
          return std::any_of(s.claims.begin(), s.claims.end(), [&](const ClaimResult& c) { return c.kind == kind; });
        }))
      continue;
    o << "\n# " << title << "\n";
    for (const auto& s : all) {
      std::vector<const ClaimResult*> mine;
      for (const auto& c : s.claims)
        if (c.kind == kind) mine.push_back(&c);
      if (mine.empty()) continue;
      Counts n;
      for (const auto* c : mine) n.add(*c);
      o << "\n## " << s.title << "\n\nSweep `" << s.sweep << "`: " << n.n << " comparisons: " << n.text() << ".";
      if (s.sequential) o << " Run with `--until-decided` (sequential p).";
      o << "\n\n" << table_of(mine, s.sequential);
    }
  }
  return o.str();
}

}  // namespace motionlab::report
