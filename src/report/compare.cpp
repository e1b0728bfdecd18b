#include "report/compare.hpp"

#include <cctype>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/error.hpp"
#include "report/stats.hpp"
#include "store/store.hpp"

namespace fs = std::filesystem;

namespace motionlab::report {

namespace {

std::string git_rev_parse(const std::string& rev) {
  // Only plain revision names go to the shell.
  for (char ch : rev)
    if (!(std::isalnum(static_cast<unsigned char>(ch)) || ch == '~' || ch == '^' || ch == '.' || ch == '/' || ch == '-' ||
          ch == '_'))
      return "";
  FILE* p = ::popen(("git rev-parse --verify --quiet '" + rev + "^{commit}' 2>/dev/null").c_str(), "r");
  if (!p) return "";
  char buf[128] = {0};
  std::string out;
  if (std::fgets(buf, sizeof buf, p)) out = buf;
  ::pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  return out;
}

std::string cell_text(const Cell& c, const std::string& metric) {
  return c.n == 0 ? "-" : pm(c, metric) + " (" + std::to_string(c.n) + ")";
}

}  // namespace

std::string resolve_version(const fs::path& db_path, const std::string& sweep, const std::string& name) {
  if (!fs::exists(db_path)) throw InputError(db_path.string() + ": no results database");
  store::Store db(db_path);
  (void)db.sweep_spec(sweep);  // InputError for an unknown sweep
  const auto versions = db.versions(sweep);
  std::string all;
  for (const auto& v : versions) all += (all.empty() ? "" : ", ") + v.version;
  if (all.empty()) all = "none";
  for (const auto& v : versions)
    if (v.version == name) return name;
  auto by_prefix = [&](const std::string& prefix) {
    std::vector<std::string> hits;
    for (const auto& v : versions)
      if (!prefix.empty() && v.version.rfind(prefix, 0) == 0) hits.push_back(v.version);
    return hits;
  };
  auto hits = by_prefix(name);
  if (hits.empty()) {
    const std::string sha = git_rev_parse(name);
    if (!sha.empty()) hits = by_prefix(sha.substr(0, 12));
  }
  if (hits.size() == 1) return hits[0];
  if (hits.size() > 1) {
    std::string h;
    for (const auto& x : hits) h += (h.empty() ? "" : ", ") + x;
    throw InputError("--compare: '" + name + "' matches several recorded versions of sweep " + sweep + " (" + h + ")");
  }
  throw InputError("--compare: sweep " + sweep + " has no results of version '" + name + "' (recorded: " + all + ")");
}

Comparison compare_versions(const fs::path& db, const std::string& sweep, const std::string& range) {
  const auto dots = range.find("..");
  if (dots == std::string::npos || dots == 0 || dots + 2 >= range.size())
    throw InputError("--compare: expected OLD..NEW, got '" + range + "'");
  Comparison c;
  c.sweep = sweep;
  c.before = resolve_version(db, sweep, range.substr(0, dots));
  c.after = resolve_version(db, sweep, range.substr(dots + 2));
  const Table a = build_table(db, sweep, c.before), b = build_table(db, sweep, c.after);
  c.title = b.title, c.split = b.split, c.columns = b.columns;
  c.cpu_before = a.cpu_kinds, c.cpu_after = b.cpu_kinds;
  for (const Row& rb : b.rows) {
    const Row* ra = nullptr;
    for (const Row& r : a.rows)
      if (r.label == rb.label) ra = &r;
    CompareRow row;
    row.label = rb.label;
    for (std::size_t k = 0; k < c.columns.size(); ++k) {
      CompareCell cell;
      cell.after = rb.cells[k];
      if (ra) cell.before = ra->cells[k];
      const Cell &x = cell.before, &y = cell.after;
      if (x.n > 0 && y.n > 0 && x.mean != 0) cell.has_delta = true, cell.delta = (y.mean - x.mean) / std::abs(x.mean);
      if (x.n >= 2 && y.n >= 2) {
        cell.has_p = true;
        cell.p = change_p(x, y, c.columns[k]);  // errors on the log scale, as the tables
        if (cell.p < kSignificance && y.mean != x.mean) {
          const bool up = y.mean > x.mean;
          cell.flag = up == higher_is_better(c.columns[k]) ? -1 : 1;
          (cell.flag > 0 ? c.worse : c.better)++;
        }
      }
      row.cells.push_back(cell);
    }
    c.rows.push_back(row);
  }
  return c;
}

std::string render_comparison(const Comparison& c) {
  std::ostringstream o;
  o << "# " << c.title << ": " << c.before << " -> " << c.after << "\n\n";
  o << "Split: " << c.split << ". Mean ± std over seeds (n runs) at each code version; the relative change and "
    << "Welch's p over the seeds (errors: on their logarithms); **worse** / *better*: moved beyond the seed noise (p < 0.05). Rows with one seed "
    << "per version cannot be tested.\n\n";
  {
    auto kinds = [](const std::map<std::string, int>& m) {
      std::string s;
      for (const auto& [k, n] : m) s += (s.empty() ? "" : ", ") + (k.empty() ? std::string("not recorded") : k) + " (" + std::to_string(n) + ")";
      return s;
    };
    bool recorded = false;
    for (const auto* m : {&c.cpu_before, &c.cpu_after})
      for (const auto& kv : *m) recorded = recorded || !kv.first.empty();
    auto keys = [](const std::map<std::string, int>& m) {
      std::vector<std::string> k;
      for (const auto& kv : m) k.push_back(kv.first);
      return k;
    };
    if (recorded && (keys(c.cpu_before) != keys(c.cpu_after) || c.cpu_before.size() > 1))
      o << "**Mixed CPUs**: " << c.before << " ran on " << kinds(c.cpu_before) << "; " << c.after << " on " << kinds(c.cpu_after)
        << ". The machine alone moves a result by about the seed noise: a flagged change may be the CPU's, not the code's.\n\n";
  }
  o << "| Row |";
  for (const auto& col : c.columns) o << " " << col << " " << c.before << " | " << c.after << " | change |";
  o << "\n|---|";
  for (std::size_t k = 0; k < c.columns.size(); ++k) o << "---|---|---|";
  o << "\n";
  for (const auto& r : c.rows) {
    o << "| " << r.label << " |";
    for (std::size_t k = 0; k < c.columns.size(); ++k) {
      const CompareCell& x = r.cells[k];
      o << " " << cell_text(x.before, c.columns[k]) << " | " << cell_text(x.after, c.columns[k]) << " | ";
      if (x.has_delta) {
        char b[64];
        std::snprintf(b, sizeof b, "%+.1f%%", 100 * x.delta);
        o << b;
        if (x.has_p) {
          std::snprintf(b, sizeof b, ", p %.3f", x.p);
          o << b;
        }
        if (x.flag > 0) o << " **worse**";
        if (x.flag < 0) o << " *better*";
      } else {
        o << "-";
      }
      o << " |";
    }
    o << "\n";
  }
  o << "\n" << c.worse << " change(s) worse and " << c.better << " better beyond the seed noise.\n";
  return o.str();
}

}  // namespace motionlab::report
