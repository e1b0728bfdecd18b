// A table as Markdown, LaTeX and HTML, with the notes under it (runs at zero motion, the CPU, the recipe,
// the evaluation noise).
#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "core/strings.hpp"
#include "report/report.hpp"
#include "report/text.hpp"

namespace motionlab::report {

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

}  // namespace motionlab::report
