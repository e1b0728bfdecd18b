#include "report/figures.hpp"

#include <fcntl.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/process.hpp"
#include "report/report.hpp"
#include "store/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::report {

namespace {

// A row's label as an x tic: its "(h)" prefix when it has one, else the label itself.
std::string short_label(const std::string& label) {
  if (!label.empty() && label[0] == '(') {
    const auto close = label.find(')');
    if (close != std::string::npos && close < 8) return label.substr(0, close + 1);
  }
  return label;
}

// A double-quoted gnuplot string.
std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    if (c == '\n') continue;
    o += c;
  }
  return o + "\"";
}

std::string num(double v) {
  if (!std::isfinite(v)) return "NaN";
  char b[32];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

bool is_error_metric(const std::string& m) { return m.find("acc") == std::string::npos && m.find(".count") == std::string::npos; }

struct RowRuns {
  std::string label;
  // The run of the lowest seed with a result the sweep reads: its newest (first_at "": figure "bev", curve
  // "loss"), or one of another version whose figure or curves were imported ("@<version>": "bev@<version>").
  std::string first_done, first_at;
};

std::vector<RowRuns> row_runs(sqlite3* h, const std::string& sweep) {
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h,
                     "SELECT w.row, w.label, w.run_id, CASE WHEN w.version IS NULL THEN NULL WHEN r.state = 'done' AND w.version = r.version THEN '' "
                     "WHEN EXISTS (SELECT 1 FROM figures f WHERE f.run_id = w.run_id AND f.name = 'bev@' || w.version) OR "
                     "EXISTS (SELECT 1 FROM curves c WHERE c.run_id = w.run_id AND c.name = 'loss@' || w.version) "
                     "THEN '@' || w.version END FROM sweep_results w JOIN runs r ON r.run_id = w.run_id "
                     "WHERE w.sweep = ?1 ORDER BY w.row, w.seed",
                     -1, &s, nullptr);
  sqlite3_bind_text(s, 1, sweep.c_str(), -1, SQLITE_TRANSIENT);
  std::map<int, RowRuns> rows;
  while (sqlite3_step(s) == SQLITE_ROW) {
    auto& r = rows[sqlite3_column_int(s, 0)];
    r.label = reinterpret_cast<const char*>(sqlite3_column_text(s, 1));
    if (sqlite3_column_type(s, 3) != SQLITE_NULL && r.first_done.empty()) {
      r.first_done = reinterpret_cast<const char*>(sqlite3_column_text(s, 2));
      r.first_at = reinterpret_cast<const char*>(sqlite3_column_text(s, 3));
    }
  }
  sqlite3_finalize(s);
  std::vector<RowRuns> out;
  for (auto& [k, r] : rows) out.push_back(r);
  return out;
}

// The plotting commands run once per output format; `terminal` picks the size.
std::string wrap(const std::string& name, const std::string& data, const std::string& plot, int w, int h) {
  std::ostringstream o;
  o << "# motionlab figure '" << name << "': run `gnuplot " << name << ".gp` to remake " << name << ".png and " << name
    << ".svg\n";
  o << data;
  o << "do for [fmt in \"png svg\"] {\n"
    << "  if (fmt eq \"png\") { set terminal pngcairo noenhanced size " << w << "," << h << " font \"sans,10\" background rgb \"white\" }\n"
    << "  if (fmt eq \"svg\") { set terminal svg noenhanced size " << w << "," << h << " font \"sans,11\" background rgb \"white\" }\n"
    << "  set output \"" << name << ".\" . fmt\n"
    << plot << "  set output\n}\n";
  return o.str();
}

std::string bars_script(const Table& t) {
  // Error columns with at least one value; a series without any value is left out (gnuplot refuses a
  // histogram with no valid point).
  std::vector<std::size_t> cols;
  std::vector<bool> ours, paper;
  bool long_labels = false;
  for (const auto& r : t.rows) long_labels = long_labels || short_label(r.label).size() > 5;
  for (std::size_t k = 0; k < t.columns.size(); ++k) {
    if (!is_error_metric(t.columns[k])) continue;
    bool o = false, p = false;
    for (const auto& r : t.rows) o = o || r.cells[k].n > 0, p = p || r.cells[k].has_paper;
    if (!o && !p) continue;
    cols.push_back(k), ours.push_back(o), paper.push_back(p);
  }
  if (cols.empty() || t.rows.empty()) return "";
  std::ostringstream data, plot;
  for (std::size_t c = 0; c < cols.size(); ++c) {
    data << "$bars" << c << " << EOD\n";
    for (const auto& r : t.rows) {
      const Cell& cell = r.cells[cols[c]];
      data << quoted(short_label(r.label)) << " " << (cell.n ? num(cell.mean) : "NaN") << " " << (cell.n > 1 ? num(cell.std) : "0")
           << " " << (cell.has_paper ? num(cell.paper) : "NaN") << " 0\n";
    }
    data << "EOD\n";
  }
  plot << "  set multiplot layout 1," << cols.size() << " title " << quoted(t.title + " (" + t.split + ")") << "\n"
       << "  set style data histograms\n  set style histogram errorbars gap 1 lw 1\n"
       << "  set style fill solid 0.85 border -1\n  set boxwidth 0.9\n  set grid ytics\n  set yrange [0:*]\n"
       << (long_labels ? "  set xtics rotate by -35 nomirror scale 0\n" : "  set xtics nomirror scale 0\n")
       << "  set key top right\n  set ylabel \"mean error (m)\"\n";
  for (std::size_t c = 0; c < cols.size(); ++c) {
    const std::string block = "$bars" + std::to_string(c);
    plot << "  set title " << quoted(t.columns[cols[c]]) << "\n  plot ";
    if (ours[c]) plot << block << " using 2:3:xtic(1) title \"motionlab\" lc rgb \"#4878a8\"";
    if (ours[c] && paper[c]) plot << ", ";
    if (paper[c]) plot << block << " using 4:5" << (ours[c] ? "" : ":xtic(1)") << " title \"paper\" lc rgb \"#bbbbbb\"";
    plot << "\n";
  }
  plot << "  unset multiplot\n";
  const int w = std::max(600, int(cols.size()) * std::max(300, int(t.rows.size()) * 60));
  return wrap("bars", data.str(), plot.str(), w, 420);
}

std::string curves_script(sqlite3* h, const std::vector<RowRuns>& rows) {
  // stage -> row -> (epoch, loss)
  std::vector<std::string> stages;
  std::map<std::string, std::map<std::size_t, std::vector<std::pair<int, double>>>> data;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (rows[k].first_done.empty()) continue;
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(h, "SELECT stage, epoch, value FROM curves WHERE run_id = ?1 AND name = ?2 ORDER BY rowid", -1, &s,
                       nullptr);
    sqlite3_bind_text(s, 1, rows[k].first_done.c_str(), -1, SQLITE_TRANSIENT);
    const std::string loss = "loss" + rows[k].first_at;
    sqlite3_bind_text(s, 2, loss.c_str(), -1, SQLITE_TRANSIENT);
    while (sqlite3_step(s) == SQLITE_ROW) {
      const std::string st = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
      if (!data.count(st)) stages.push_back(st);
      data[st][k].push_back({sqlite3_column_int(s, 1), sqlite3_column_double(s, 2)});
    }
    sqlite3_finalize(s);
  }
  if (stages.empty()) return "";
  std::ostringstream d, plot;
  plot << "  set multiplot layout 1," << stages.size() << " title \"training loss per epoch (first seed of each row)\"\n"
       << "  set grid\n  set logscale y\n  set xlabel \"epoch\"\n  set ylabel \"loss\"\n  set key top right\n";
  for (std::size_t si = 0; si < stages.size(); ++si) {
    const auto& by_row = data[stages[si]];
    std::vector<std::string> parts;
    for (const auto& [k, pts] : by_row) {
      std::vector<std::pair<int, double>> sorted = pts;
      std::sort(sorted.begin(), sorted.end());
      d << "$c" << si << "_" << k << " << EOD\n";
      for (const auto& [e, v] : sorted) d << e << " " << num(v) << "\n";
      d << "EOD\n";
      parts.push_back("$c" + std::to_string(si) + "_" + std::to_string(k) + " using 1:2 with linespoints pt 7 ps 0.5 lw 1.5 title " +
                      quoted(short_label(rows[k].label)));
    }
    plot << "  set title " << quoted("stage " + stages[si]) << "\n  plot ";
    for (std::size_t p = 0; p < parts.size(); ++p) plot << (p ? ", " : "") << parts[p];
    plot << "\n";
  }
  plot << "  unset multiplot\n";
  return wrap("curves", d.str(), plot.str(), 520 * int(stages.size()) + 80, 420);
}

std::string bev_script(const std::string& name, const std::string& label, const json& f) {
  const double cell = f.value("cell_m", 0.25), x0 = f.value("x_min", -32.0), y0 = f.value("y_min", -32.0);
  const int H = f.value("H", 256), W = f.value("W", 256);
  // Per panel (GT, prediction): non-empty cells as squares, light red where that panel says FG, grey
  // elsewhere; arrows of the moving cells (every second cell in each direction), red FG, blue BG.
  std::ostringstream occ[2][2], arrows[2][2];  // [panel gt/pred][bg/fg]
  std::size_t n = 0;
  bool has_pred_fg = false;
  for (const auto& c : f.at("cells")) {
    const int i = c[0], j = c[1], gt_fg = c[2], pred_fg = c[3];
    const double x = x0 + (i + 0.5) * cell, y = y0 + (j + 0.5) * cell;
    occ[0][gt_fg == 1] << num(x) << " " << num(y) << "\n";
    occ[1][pred_fg == 1] << num(x) << " " << num(y) << "\n";
    ++n;
    has_pred_fg = has_pred_fg || pred_fg >= 0;
    if (i % 2 || j % 2) continue;
    const double g[2] = {int(c[4]) / 100.0, int(c[5]) / 100.0}, p[2] = {int(c[6]) / 100.0, int(c[7]) / 100.0};
    if (g[0] != 0 || g[1] != 0) arrows[0][gt_fg == 1] << num(x) << " " << num(y) << " " << num(g[0]) << " " << num(g[1]) << "\n";
    if (p[0] != 0 || p[1] != 0) arrows[1][pred_fg != 0] << num(x) << " " << num(y) << " " << num(p[0]) << " " << num(p[1]) << "\n";
  }
  if (n == 0) return "";
  std::ostringstream d, plot;
  const char* names[2][2] = {{"$gt_bg", "$gt_fg"}, {"$pred_bg", "$pred_fg"}};
  const char* cells[2][2] = {{"$gt_bg_cells", "$gt_fg_cells"}, {"$pred_bg_cells", "$pred_fg_cells"}};
  d << "$occ << EOD\n" << occ[0][0].str() << occ[0][1].str() << "EOD\n";
  for (int p = 0; p < 2; ++p)
    for (int k = 0; k < 2; ++k) {
      d << names[p][k] << " << EOD\n" << arrows[p][k].str() << "EOD\n";
      d << cells[p][k] << " << EOD\n" << occ[p][k].str() << "EOD\n";
    }
  const std::string sample = f.value("sample", "");
  const std::string half = num(cell / 2);
  plot << "  set multiplot layout 1,2 title " << quoted(label + " - test sample " + sample + " (arrows: 1 s displacement)") << "\n"
       << "  set size ratio -1\n  set xrange [" << num(x0 + 8 * cell) << ":" << num(x0 + (H - 8) * cell) << "]\n"
       << "  set yrange [" << num(y0 + 8 * cell) << ":" << num(y0 + (W - 8) * cell) << "]\n"
       << "  set xlabel \"x (m)\"\n  set ylabel \"y (m)\"\n  set key top left opaque box\n  set style fill solid 1.0 noborder\n";
  for (int p = 0; p < 2; ++p) {
    const bool colour = p == 0 || has_pred_fg;
    plot << "  set title " << quoted(p == 0 ? "ground truth (FG/BG from boxes)" : colour ? "prediction (predicted FG/BG)" : "prediction (no FG/BG head)")
         << "\n  plot ";
    std::vector<std::string> parts;
    if (!occ[p][0].str().empty())
      parts.push_back(std::string(cells[p][0]) + " using 1:2:(" + half + "):(" + half + ") with boxxy lc rgb \"#d9d9d9\" title \"BG cell\"");
    if (!occ[p][1].str().empty())
      parts.push_back(std::string(cells[p][1]) + " using 1:2:(" + half + "):(" + half + ") with boxxy lc rgb \"#f4b6b6\" title \"FG cell\"");
    if (!arrows[p][1].str().empty())
      parts.push_back(std::string(names[p][1]) + " using 1:2:3:4 with vectors head size 0.35,20 filled lw 1.2 lc rgb \"" +
                      (colour ? "#d62728" : "#333333") + "\" title " + quoted(colour ? "FG motion" : "motion"));
    if (!arrows[p][0].str().empty())
      parts.push_back(std::string(names[p][0]) + " using 1:2:3:4 with vectors head size 0.35,20 filled lw 1.2 lc rgb \"#1f77b4\" title \"BG motion\"");
    for (std::size_t q = 0; q < parts.size(); ++q) plot << (q ? ", " : "") << parts[q];
    plot << "\n";
  }
  plot << "  unset multiplot\n";
  return wrap(name, d.str(), plot.str(), 1200, 620);
}

// Runs `gnuplot script` in `dir`; RuntimeFailure with the end of its output when it fails.
void run_gnuplot(const std::string& gnuplot, const fs::path& dir, const std::string& script) {
  const fs::path log = dir / (script + ".log");
  const pid_t pid = ::fork();
  if (pid < 0) throw RuntimeFailure("fork failed");
  if (pid == 0) {
    if (::chdir(dir.c_str()) != 0) _exit(126);
    redirect_child_stdio(log.c_str(), false);
    ::execlp(gnuplot.c_str(), gnuplot.c_str(), script.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
    std::string tail = fs::exists(log) ? read_file(log) : "";
    while (!tail.empty() && (tail.back() == '\n' || tail.back() == ' ')) tail.pop_back();
    const auto nl = tail.rfind('\n');
    if (nl != std::string::npos) tail = tail.substr(nl + 1);
    throw RuntimeFailure("gnuplot failed on " + (dir / script).string() + (tail.empty() ? "" : ": " + tail));
  }
  fs::remove(log);
}

}  // namespace

std::string base64(const std::string& in) {
  static const char* const k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (unsigned(std::uint8_t(in[i])) << 16) | (unsigned(std::uint8_t(in[i + 1])) << 8) | std::uint8_t(in[i + 2]);
    out += k[v >> 18], out += k[(v >> 12) & 63], out += k[(v >> 6) & 63], out += k[v & 63];
  }
  if (i + 1 == in.size()) {
    const unsigned v = unsigned(std::uint8_t(in[i])) << 16;
    out += k[v >> 18], out += k[(v >> 12) & 63], out += "==";
  } else if (i + 2 == in.size()) {
    const unsigned v = (unsigned(std::uint8_t(in[i])) << 16) | (unsigned(std::uint8_t(in[i + 1])) << 8);
    out += k[v >> 18], out += k[(v >> 12) & 63], out += k[(v >> 6) & 63], out += '=';
  }
  return out;
}

std::string find_gnuplot() {
  if (const char* e = std::getenv("MOTIONLAB_GNUPLOT")) {
    const std::string v = e;
    if (v.empty() || v == "off" || v == "none") return "";
    return v;
  }
  const char* path = std::getenv("PATH");
  std::stringstream ss(path ? path : "/usr/bin:/bin");
  std::string d;
  while (std::getline(ss, d, ':')) {
    const fs::path p = fs::path(d.empty() ? "." : d) / "gnuplot";
    if (::access(p.c_str(), X_OK) == 0) return p.string();
  }
  return "";
}

std::vector<std::pair<std::string, std::string>> figure_scripts(const fs::path& db_path, const Table& t) {
  store::Store db(db_path);
  sqlite3* h = db.handle();
  db.prepare_sweep_results();
  const auto rows = row_runs(h, t.sweep);
  std::vector<std::pair<std::string, std::string>> out;
  if (auto s = bars_script(t); !s.empty()) out.push_back({"bars", s});
  if (auto s = curves_script(h, rows); !s.empty()) out.push_back({"curves", s});
  for (std::size_t k = 0; k < rows.size(); ++k) {
    if (rows[k].first_done.empty()) continue;
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(h, "SELECT data_json FROM figures WHERE run_id = ?1 AND name = ?2", -1, &s, nullptr);
    sqlite3_bind_text(s, 1, rows[k].first_done.c_str(), -1, SQLITE_TRANSIENT);
    const std::string bev = "bev" + rows[k].first_at;
    sqlite3_bind_text(s, 2, bev.c_str(), -1, SQLITE_TRANSIENT);
    std::string text;
    if (sqlite3_step(s) == SQLITE_ROW) text = reinterpret_cast<const char*>(sqlite3_column_text(s, 0));
    sqlite3_finalize(s);
    if (text.empty()) continue;
    json f;
    try {
      f = json::parse(text);
    } catch (const std::exception& e) {
      throw InputError(db_path.string() + ": figures.data_json of run " + rows[k].first_done + " is not JSON (" + e.what() + ")");
    }
    const std::string name = "bev_row" + std::to_string(k + 1);
    if (auto sc = bev_script(name, rows[k].label, f); !sc.empty()) out.push_back({name, sc});
  }
  return out;
}

std::vector<Figure> render_figures(const fs::path& db, const Table& t, const fs::path& out, const std::string& gnuplot) {
  const auto scripts = figure_scripts(db, t);
  const fs::path final_dir = out / "figures" / t.sweep;
  const fs::path tmp = out / "figures" / ("." + t.sweep + ".tmp-" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  std::vector<Figure> figs;
  try {
    for (const auto& [name, script] : scripts) {
      write_file_atomic(tmp / (name + ".gp"), script);
      run_gnuplot(gnuplot, tmp, name + ".gp");
      Figure f;
      f.name = name;
      f.title = name == "bars" ? "Mean errors per row (std over seeds as error bars; the paper in grey)"
                : name == "curves" ? "Training curves"
                                   : "BEV motion field, row " + name.substr(7);
      f.png = fs::path("figures") / t.sweep / (name + ".png");
      std::string svg = read_file(tmp / (name + ".svg"));
      const auto at = svg.find("<svg");
      f.svg = at == std::string::npos ? svg : svg.substr(at);
      if (!fs::exists(tmp / (name + ".png"))) throw RuntimeFailure("gnuplot made no " + (tmp / (name + ".png")).string());
      if (f.svg.size() > kInlineSvgLimit) f.png_base64 = base64(read_file(tmp / (name + ".png")));
      figs.push_back(std::move(f));
    }
  } catch (...) {
    fs::remove_all(tmp);
    throw;
  }
  fs::remove_all(final_dir);
  fs::rename(tmp, final_dir);
  return figs;
}

}  // namespace motionlab::report
