#include "report/factorial.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <sstream>

#include "report/stats.hpp"
#include "report/text.hpp"

namespace motionlab::report {

namespace {

using Assignment = std::vector<std::string>;  // one level per axis, in axis order

// "a=1 / b=x" -> {{"a", "1"}, {"b", "x"}}; empty when a part has no '='.
std::vector<std::pair<std::string, std::string>> parse_label(const std::string& label) {
  std::vector<std::pair<std::string, std::string>> out;
  std::size_t start = 0;
  while (start <= label.size()) {
    std::size_t end = label.find(" / ", start);
    if (end == std::string::npos) end = label.size();
    const std::string part = label.substr(start, end - start);
    const auto eq = part.find('=');
    if (eq == std::string::npos || eq == 0) return {};
    out.emplace_back(part.substr(0, eq), part.substr(eq + 1));
    start = end + 3;
  }
  return out;
}

EffectValue summarise(const std::vector<double>& d) {
  EffectValue e;
  e.n = int(d.size());
  if (d.empty()) return e;
  for (double x : d) e.mean += x;
  e.mean /= double(e.n);
  e.lo = e.hi = e.mean;
  if (e.n >= 2) {
    double ss = 0;
    for (double x : d) ss += (x - e.mean) * (x - e.mean);
    const double half = student_t_975(double(e.n - 1)) * std::sqrt(ss / double(e.n - 1)) / std::sqrt(double(e.n));
    e.lo = e.mean - half;
    e.hi = e.mean + half;
  }
  return e;
}

}  // namespace

double student_t_975(double df) {
  // Solve P(|T| >= t) = 0.05 by bisection (the two-sided p falls monotonically in t).
  double lo = 0, hi = 1e4;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (student_t_two_sided_p(mid, df) > 0.05) lo = mid;
    else hi = mid;
  }
  return 0.5 * (lo + hi);
}

std::optional<FactorialAnalysis> factorial_effects(const nlohmann::json& spec, const std::vector<Observation>& runs,
                                                   const std::vector<std::string>& columns) {
  std::set<std::string> grid_keys;
  const auto axes = spec.value("axes", nlohmann::json::array());
  if (axes.empty()) return std::nullopt;
  for (const auto& ax : axes) {
    if (ax.value("kind", "") != "grid" || !ax.value("when", nlohmann::json::object()).empty()) return std::nullopt;
    for (auto it = ax["values"].begin(); it != ax["values"].end(); ++it) grid_keys.insert(it.key());
  }
  if (runs.empty()) return std::nullopt;

  FactorialAnalysis fa;
  // Axis order and level order: as the rows name them (the spec's order).
  std::map<Assignment, std::map<std::int64_t, const Observation*>> cells;
  for (const auto& r : runs) {
    const auto parts = parse_label(r.label);
    if (parts.size() != grid_keys.size()) return std::nullopt;
    if (fa.axes.empty())
      for (const auto& [k, v] : parts) fa.axes.push_back(k);
    Assignment a;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (parts[i].first != fa.axes[i] || !grid_keys.count(parts[i].first)) return std::nullopt;
      auto& lv = fa.levels[parts[i].first];
      if (std::find(lv.begin(), lv.end(), parts[i].second) == lv.end()) lv.push_back(parts[i].second);
      a.push_back(parts[i].second);
    }
    cells[a][r.seed] = &r;
  }
  bool any = false;
  for (const auto& [k, lv] : fa.levels) any = any || lv.size() >= 2;
  if (!any) return std::nullopt;

  auto value = [&](const Assignment& a, std::int64_t seed, const std::string& col, double& out) {
    const auto c = cells.find(a);
    if (c == cells.end()) return false;
    const auto s = c->second.find(seed);
    if (s == c->second.end()) return false;
    const auto v = s->second->values.find(col);
    if (v == s->second->values.end()) return false;
    out = v->second;
    return true;
  };

  const std::size_t na = fa.axes.size();
  // Main effects: axis i from its first level to each other level, paired over the other axes and the seeds.
  for (std::size_t i = 0; i < na; ++i) {
    const auto& lv = fa.levels[fa.axes[i]];
    for (std::size_t l = 1; l < lv.size(); ++l) {
      Effect e{fa.axes[i], lv[0], lv[l], "", "", "", 0, {}};
      std::set<Assignment> used;
      for (const auto& col : columns) {
        std::vector<double> d;
        for (const auto& [a, seeds] : cells) {
          if (a[i] != lv[0]) continue;
          Assignment b = a;
          b[i] = lv[l];
          for (const auto& [seed, obs] : seeds) {
            double x0, x1;
            if (value(a, seed, col, x0) && value(b, seed, col, x1)) {
              d.push_back(x1 - x0);
              used.insert(a);
            }
          }
        }
        e.columns.push_back(summarise(d));
      }
      e.cells = int(used.size());
      fa.main.push_back(e);
    }
  }
  // Two-way interactions: (effect of i's flip where j is flipped) - (where it is not).
  for (std::size_t i = 0; i < na; ++i)
    for (std::size_t j = i + 1; j < na; ++j) {
      const auto& li = fa.levels[fa.axes[i]];
      const auto& lj = fa.levels[fa.axes[j]];
      for (std::size_t l = 1; l < li.size(); ++l)
        for (std::size_t m = 1; m < lj.size(); ++m) {
          Effect e{fa.axes[i], li[0], li[l], fa.axes[j], lj[0], lj[m], 0, {}};
          std::set<Assignment> used;
          for (const auto& col : columns) {
            std::vector<double> d;
            for (const auto& [a, seeds] : cells) {
              if (a[i] != li[0] || a[j] != lj[0]) continue;
              Assignment a10 = a, a01 = a, a11 = a;
              a10[i] = li[l];
              a01[j] = lj[m];
              a11[i] = li[l];
              a11[j] = lj[m];
              for (const auto& [seed, obs] : seeds) {
                double x00, x10, x01, x11;
                if (value(a, seed, col, x00) && value(a10, seed, col, x10) && value(a01, seed, col, x01) &&
                    value(a11, seed, col, x11)) {
                  d.push_back((x11 - x01) - (x10 - x00));
                  used.insert(a);
                }
              }
            }
            e.columns.push_back(summarise(d));
          }
          e.cells = int(used.size());
          if (e.cells > 0) fa.interactions.push_back(e);
        }
    }
  return fa;
}

namespace {

bool is_accuracy(const std::string& column) { return column.find("acc") != std::string::npos; }

std::string signed_num(double v, bool acc) {
  char b[32];
  if (acc) std::snprintf(b, sizeof b, "%+.1f", 100 * v);
  else std::snprintf(b, sizeof b, "%+.4f", v);
  return b;
}

struct TextRow {
  std::string what, change;
  int cells = 0;
  std::vector<std::pair<std::string, bool>> values;  // text, interval excludes 0
};

// Axis names and levels pass through `esc`; the arrow and the times sign are written as given.
std::vector<TextRow> text_rows(const std::vector<Effect>& effects, const std::vector<std::string>& columns,
                               const char* arrow, const char* times, std::string (*esc)(const std::string&)) {
  std::vector<TextRow> out;
  for (const auto& e : effects) {
    TextRow r;
    r.what = e.by.empty() ? esc(e.axis) : esc(e.axis) + times + esc(e.by);
    r.change = esc(e.from) + arrow + esc(e.to);
    if (!e.by.empty()) r.change = "(" + r.change + ")" + times + "(" + esc(e.by_from) + arrow + esc(e.by_to) + ")";
    r.cells = e.cells;
    for (std::size_t k = 0; k < e.columns.size() && k < columns.size(); ++k) {
      const EffectValue& v = e.columns[k];
      const bool acc = is_accuracy(columns[k]);
      if (v.n == 0) {
        r.values.emplace_back("-", false);
        continue;
      }
      std::string t = signed_num(v.mean, acc);
      if (v.n >= 2) t += " [" + signed_num(v.lo, acc) + ", " + signed_num(v.hi, acc) + "]";
      t += " (n " + std::to_string(v.n) + ")";
      r.values.emplace_back(t, v.n >= 2 && (v.lo > 0 || v.hi < 0));
    }
    out.push_back(r);
  }
  return out;
}

const char* kExplain =
    "Main effect: the mean change of a column when the axis goes from its first level to another, over every "
    "combination of the other axes and every seed (runs paired by seed number), with its 95 % interval (Student t); "
    "bold where the interval excludes 0. Interaction: how much the first axis's effect changes when the second axis "
    "flips. Cells: combinations of the other axes that had every corner; n: paired differences. Accuracy columns in "
    "percentage points.";

// The main-effects table, then the interactions when there are any.
template <class F>
void each_table(const FactorialAnalysis& f, F&& table) {
  table("Main effects", f.main);
  if (!f.interactions.empty()) table("Two-way interactions", f.interactions);
}

}  // namespace

std::string render_factorial_markdown(const FactorialAnalysis& f, const std::vector<std::string>& columns) {
  std::ostringstream o;
  auto table = [&](const std::string& title, const std::vector<Effect>& effects) {
    o << "\n## " << title << "\n\n| Axis | Change | Cells |";
    for (const auto& c : columns) o << " " << c << " |";
    o << "\n|---|---|---|";
    for (std::size_t i = 0; i < columns.size(); ++i) o << "---|";
    o << "\n";
    for (const auto& r : text_rows(effects, columns, " \u2192 ", " \u00d7 ", [](const std::string& x) { return x; })) {
      o << "| " << r.what << " | " << r.change << " | " << r.cells << " |";
      for (const auto& [t, sig] : r.values) o << " " << (sig ? "**" + t + "**" : t) << " |";
      o << "\n";
    }
  };
  o << "\n" << kExplain << "\n";
  each_table(f, table);
  return o.str();
}

std::string render_factorial_latex(const FactorialAnalysis& f, const std::vector<std::string>& columns) {
  auto esc = tex_escape;
  std::ostringstream o;
  auto table = [&](const std::string& title, const std::vector<Effect>& effects) {
    o << "\\begin{table}[t]\n\\centering\n\\small\n\\begin{tabular}{l l r";
    for (std::size_t i = 0; i < columns.size(); ++i) o << " r";
    o << "}\n\\toprule\nAxis & Change & Cells";
    for (const auto& c : columns) o << " & " << esc(c);
    o << " \\\\\n\\midrule\n";
    for (const auto& r : text_rows(effects, columns, " $\\to$ ", " $\\times$ ", tex_escape)) {
      o << r.what << " & " << r.change << " & " << r.cells;
      for (const auto& [t, sig] : r.values) o << " & " << (sig ? "\\textbf{" + esc(t) + "}" : esc(t));
      o << " \\\\\n";
    }
    o << "\\bottomrule\n\\end{tabular}\n\\caption{" << title << ". " << esc(kExplain) << "}\n\\end{table}\n";
  };
  each_table(f, table);
  return o.str();
}

std::string render_factorial_html(const FactorialAnalysis& f, const std::vector<std::string>& columns) {
  auto esc = html_escape;
  std::ostringstream o;
  auto table = [&](const std::string& title, const std::vector<Effect>& effects) {
    o << "<h2>" << title << "</h2>\n<table><tr><th>Axis</th><th>Change</th><th>Cells</th>";
    for (const auto& c : columns) o << "<th>" << esc(c) << "</th>";
    o << "</tr>\n";
    for (const auto& r : text_rows(effects, columns, " \u2192 ", " \u00d7 ", html_escape)) {
      o << "<tr><td>" << r.what << "</td><td>" << r.change << "</td><td>" << r.cells << "</td>";
      for (const auto& [t, sig] : r.values) o << "<td" << (sig ? " class=\"best\"" : "") << ">" << esc(t) << "</td>";
      o << "</tr>\n";
    }
    o << "</table>\n";
  };
  o << "<p>" << esc(kExplain) << "</p>\n";
  each_table(f, table);
  return o.str();
}

}  // namespace motionlab::report
