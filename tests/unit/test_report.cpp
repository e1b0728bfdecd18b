// The report writers (golden files on a fixed database), claims and verdicts from the store, figures.
#include <gtest/gtest.h>

#include <sqlite3.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <map>
#include <set>
#include <sstream>

#include "config/experiment.hpp"
#include "core/error.hpp"
#include "core/fs.hpp"
#include "report/claims.hpp"
#include "report/compare.hpp"
#include "report/report.hpp"
#include "report/stats.hpp"
#include "store/store.hpp"
#include "support/testing.hpp"
#include "sweep/spec.hpp"

using namespace motionlab;
namespace fs = std::filesystem;

namespace {

// A fixed database: a sweep of three rows, two seeds each, known metrics.
fs::path fixed_db(const test::TempDir& d, const nlohmann::json& claims = nullptr) {
  const fs::path db = d / "fixed.sqlite";
  store::Store s(db);
  nlohmann::json spec = {
      {"name", "fixed"},
      {"title", "Fixed ablation"},
      {"axes", {{{"kind", "variants"},
                 {"variants",
                  {{{"label", "(a) Chamfer-L2 (baseline)"}, {"reference", {{"static", 0.524}, {"slow", 0.824}, {"fast", 2.274}}}},
                   {{"label", "(d) Chamfer-GM"}, {"reference", {{"static", 0.077}, {"slow", 0.406}, {"fast", 1.662}}}},
                   {{"label", "(h) RCCD + smooth"}, {"reference", {{"static", 0.039}}}}}}}}},
      {"report", {{"columns", {"static.mean", "slow.mean", "fast.mean", "fg_acc"}}, {"baseline", "(a) Chamfer-L2 (baseline)"}}}};
  if (!claims.is_null()) spec["report"]["claims"] = claims;
  s.upsert_sweep("fixed", spec);
  const char* labels[3] = {"(a) Chamfer-L2 (baseline)", "(d) Chamfer-GM", "(h) RCCD + smooth"};
  const double vals[3][2][4] = {{{0.5, 0.8, 2.2, 0.90}, {0.6, 0.9, 2.4, 0.92}},
                                {{0.08, 0.40, 1.70, 0.93}, {0.10, 0.42, 1.60, 0.95}},
                                {{0.04, 0.24, 1.10, 0.96}, {0.04, 0.26, 1.20, 0.94}}};
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 2; ++k) {
      const std::string id = "r" + std::to_string(r) + "s" + std::to_string(k);
      s.add_sweep_run("fixed", id, "g" + std::to_string(r), r, labels[r], k, nlohmann::json::object());
      d.write(id + "/metrics.json", nlohmann::json{{"split", "test"},
                                                   {"static", {{"count", 10}, {"mean", vals[r][k][0]}, {"median", 0.0}}},
                                                   {"slow", {{"count", 10}, {"mean", vals[r][k][1]}, {"median", 0.1}}},
                                                   {"fast", {{"count", 10}, {"mean", vals[r][k][2]}, {"median", 1.0}}},
                                                   {"bg_acc", 0.9}, {"fg_acc", vals[r][k][3]}, {"overall_acc", 0.9}}
                                        .dump());
      d.write(id + "/status.json", R"({"state": "done"})");
      if (k == 0) {  // curves and a BEV figure for the first seed of each row (row 2: none)
        std::string curves;
        for (int e = 1; e <= 3; ++e)
          curves += nlohmann::json{{"stage", "motion"}, {"epoch", e}, {"loss", 1.0 / (e + r)}, {"terms", {{"static", 0.1}}}}.dump() + "\n";
        d.write(id + "/train.jsonl", curves);
        if (r != 1) {
          // 10 x 10 cells of which the even (i, j) carry arrows: 25 cells; GT FG moving on the left half,
          // predicted FG moving on the top half, everything else still.
          nlohmann::json cells = nlohmann::json::array();
          for (int i = 8; i < 18; ++i)
            for (int j = 8; j < 18; ++j) {
              const bool gt_fg = i < 13, pred_fg = j < 13;
              cells.push_back({i, j, gt_fg ? 1 : 0, pred_fg ? 1 : 0, gt_fg ? 120 : 0, gt_fg ? -40 : 0, pred_fg ? 90 : 0, 0});
            }
          d.write(id + "/bev_figure.json", nlohmann::json{{"sample", "tok" + std::to_string(r)}, {"H", 26}, {"W", 26}, {"cell_m", 0.25},
                                                          {"x_min", -3.25}, {"y_min", -3.25}, {"border", 8}, {"cells", cells}}.dump());
        }
      }
      s.import_run(id, d / id);
    }
  return db;
}

// The lines of a datablock `name << EOD ... EOD` in a gnuplot script.
int datablock_lines(const std::string& script, const std::string& name) {
  const auto at = script.find(name + " << EOD\n");
  if (at == std::string::npos) return -1;
  const auto begin = at + name.size() + 8, end = script.find("EOD\n", begin);
  return int(std::count(script.begin() + std::ptrdiff_t(begin), script.begin() + std::ptrdiff_t(end), '\n'));
}

void check_golden(const std::string& got, const std::string& name) {
  const fs::path golden = test::test_data_dir() / "report" / name;
  if (std::getenv("MOTIONLAB_UPDATE_GOLDEN")) write_file_atomic(golden, got);
  ASSERT_TRUE(fs::exists(golden)) << golden << " (set MOTIONLAB_UPDATE_GOLDEN=1 to create it)";
  EXPECT_EQ(got, read_file(golden)) << name;
}

}  // namespace

TEST(Report, TablesMatchTheGoldenFiles) {
  test::TempDir d;
  const auto t = report::build_table(fixed_db(d), "fixed");
  ASSERT_EQ(t.rows.size(), 3u);
  EXPECT_EQ(t.rows[0].cells[0].n, 2);
  EXPECT_NEAR(t.rows[0].cells[0].mean, 0.55, 1e-12);
  EXPECT_NEAR(t.rows[0].cells[0].std, std::sqrt(0.005), 1e-12);
  EXPECT_NEAR(t.rows[1].cells[0].delta, (0.09 - 0.55) / 0.55, 1e-12);
  // Welch's t-test of each row's seeds against the baseline's, on the logarithms of the errors: the -84 %
  // static change (0.5, 0.6 -> 0.08, 0.10) has p < 0.01 there, where the raw values (L2's spread 5x GM's)
  // would give 0.06 on ~1 degree of freedom.
  EXPECT_FALSE(t.rows[0].cells[0].has_p);
  ASSERT_TRUE(t.rows[1].cells[0].has_p);
  bool log_scale = false;
  EXPECT_NEAR(t.rows[1].cells[0].p, report::change_p(t.rows[0].cells[0], t.rows[1].cells[0], "static.mean", &log_scale), 1e-12);
  EXPECT_TRUE(log_scale);
  EXPECT_LT(t.rows[1].cells[0].p, 0.01);
  EXPECT_GT(report::welch_t_test(0.09, std::sqrt(0.0002), 2, 0.55, std::sqrt(0.005), 2).p, 0.05);
  // An accuracy is tested on its values.
  report::change_p(t.rows[0].cells[3], t.rows[1].cells[3], "fg_acc", &log_scale);
  EXPECT_FALSE(log_scale);
  EXPECT_TRUE(t.rows[2].cells[0].best);
  EXPECT_TRUE(t.rows[2].cells[3].best);  // accuracy: the highest is best
  check_golden(report::render_markdown(t), "fixed.md");
  check_golden(report::render_latex(t), "fixed.tex");
  check_golden(report::render_html(t), "fixed.html");
}

// Main effects and interactions of a 2 x 2 grid with two seeds, against a hand computation.
TEST(Factorial, EffectsMatchAHandComputation) {
  const nlohmann::json spec = {{"axes", {{{"kind", "grid"}, {"when", nlohmann::json::object()},
                                         {"values", {{"a", {0, 1}}, {"b", {"x", "y"}}}}}}}};
  // static.mean of (a, b) for seeds 0 and 1.
  const std::map<std::string, std::array<double, 2>> v{
      {"a=0 / b=x", {1.0, 1.2}}, {"a=1 / b=x", {0.6, 0.9}}, {"a=0 / b=y", {2.0, 2.1}}, {"a=1 / b=y", {1.0, 1.4}}};
  std::vector<report::Observation> obs;
  for (const char* label : {"a=0 / b=x", "a=1 / b=x", "a=0 / b=y", "a=1 / b=y"})
    for (int seed = 0; seed < 2; ++seed) obs.push_back({label, seed, {{"static.mean", v.at(label)[std::size_t(seed)]}}});
  const auto f = report::factorial_effects(spec, obs, {"static.mean"});
  ASSERT_TRUE(f.has_value());
  EXPECT_EQ(f->axes, (std::vector<std::string>{"a", "b"}));
  ASSERT_EQ(f->main.size(), 2u);
  ASSERT_EQ(f->interactions.size(), 1u);
  // a: 0 -> 1, paired differences -0.4, -0.3 (b = x), -1.0, -0.7 (b = y): mean -0.6, sd sqrt(0.1), t(3) = 3.18245.
  const auto& ea = f->main[0].columns[0];
  EXPECT_EQ(f->main[0].axis, "a");
  EXPECT_EQ(f->main[0].from, "0");
  EXPECT_EQ(f->main[0].to, "1");
  EXPECT_EQ(f->main[0].cells, 2);
  EXPECT_EQ(ea.n, 4);
  EXPECT_NEAR(ea.mean, -0.6, 1e-12);
  const double half_a = 3.182446305284263 * std::sqrt(0.1) / 2.0;
  EXPECT_NEAR(ea.lo, -0.6 - half_a, 1e-6);
  EXPECT_NEAR(ea.hi, -0.6 + half_a, 1e-6);
  // b: x -> y: 1.0, 0.9, 0.4, 0.5: mean 0.7, sd sqrt(0.26 / 3).
  const auto& eb = f->main[1].columns[0];
  EXPECT_NEAR(eb.mean, 0.7, 1e-12);
  EXPECT_NEAR(eb.hi - eb.mean, 3.182446305284263 * std::sqrt(0.26 / 3) / 2.0, 1e-6);
  // a x b: per seed (1.0 - 2.0) - (0.6 - 1.0) = -0.6 and (1.4 - 2.1) - (0.9 - 1.2) = -0.4; t(1) = 12.7062.
  const auto& ab = f->interactions[0].columns[0];
  EXPECT_EQ(ab.n, 2);
  EXPECT_NEAR(ab.mean, -0.5, 1e-12);
  EXPECT_NEAR(ab.hi - ab.mean, 12.706204736174698 * std::sqrt(0.02) / std::sqrt(2.0), 1e-5);
  // A missing run drops only the pairs it belongs to.
  auto fewer = obs;
  fewer.pop_back();  // a=1 / b=y, seed 1
  const auto g = report::factorial_effects(spec, fewer, {"static.mean"});
  EXPECT_EQ(g->main[0].columns[0].n, 3);
  EXPECT_NEAR(g->main[0].columns[0].mean, (-0.4 - 0.3 - 1.0) / 3, 1e-12);
  EXPECT_EQ(g->interactions[0].columns[0].n, 1);
  // Rendered: the effect and its interval, bold as the interval excludes 0.
  const std::string md = report::render_factorial_markdown(*f, {"static.mean"});
  EXPECT_NE(md.find("## Main effects"), std::string::npos) << md;
  EXPECT_NE(md.find("| a | 0 \u2192 1 | 2 | **-0.6000 ["), std::string::npos) << md;
  EXPECT_NE(md.find("## Two-way interactions"), std::string::npos) << md;
  EXPECT_NE(report::render_factorial_latex(*f, {"static.mean"}).find("$\\to$"), std::string::npos);
  // Not a grid sweep, or labels that do not name the grid keys: no analysis.
  const nlohmann::json variants = {{"axes", {{{"kind", "variants"}}}}};
  EXPECT_FALSE(report::factorial_effects(variants, obs, {"static.mean"}).has_value());
  std::vector<report::Observation> odd{{"(a) row", 0, {{"static.mean", 1.0}}}};
  EXPECT_FALSE(report::factorial_effects(spec, odd, {"static.mean"}).has_value());
  EXPECT_NEAR(report::student_t_975(10), 2.228138851986, 1e-6);
}

TEST(Report, LatexCompilesWhenPdflatexIsInstalled) {
  if (std::system("command -v pdflatex > /dev/null 2>&1") != 0) GTEST_SKIP() << "pdflatex not installed";
  test::TempDir d;
  const auto t = report::build_table(fixed_db(d), "fixed");
  d.write("doc.tex", "\\documentclass{article}\\usepackage{booktabs}\\begin{document}\n" + report::render_latex(t) +
                         "\\end{document}\n");
  const auto r = test::run_process({"pdflatex", "-interaction=nonstopmode", "-halt-on-error", "doc.tex"}, d.path());
  EXPECT_EQ(r.exit_code, 0) << r.out;
}

// Claims against a hand computation (scipy.stats.ttest_rel on the logarithms): the paper's direction from
// the rows' references, from `expect`, paired tests (same seeds, one code version), Benjamini-Hochberg
// q-values over the sweep's claims and the verdicts; the scoreboard counts them, and `motionlab report`
// over every sweep writes it as paper.md.
TEST(Report, ClaimsAreTestedAgainstThePapersDirection) {
  test::TempDir d;
  const auto db = fixed_db(d, nlohmann::json::parse(R"J([
      {"claim": "GM beats L2", "from": "(a) Chamfer-L2 (baseline)", "to": "(d) Chamfer-GM", "metric": "static.mean"},
      {"claim": "smoothness lowers slow and fast", "from": "(d) Chamfer-GM", "to": "(h) RCCD + smooth", "metrics": ["slow.mean"], "expect": "lower"},
      {"claim": "a claim the data turns", "from": "(d) Chamfer-GM", "to": "(h) RCCD + smooth", "metric": "fast.mean", "paper": {"from": 1.0, "to": 2.0}},
      {"claim": "PreSegNet", "from": "(a) Chamfer-L2 (baseline)", "to": "(h) RCCD + smooth", "metric": "presegnet.fg_acc", "expect": "higher"},
      {"claim": "the head finds more FG", "from": "(a) Chamfer-L2 (baseline)", "to": "(h) RCCD + smooth", "metric": "fg_acc", "expect": "higher"}
    ])J"));
  const auto c = report::evaluate_claims(db, "fixed");
  ASSERT_EQ(c.claims.size(), 5u);
  // (a) -> (d) static: paper 0.524 -> 0.077 (the rows' references); ours 0.5, 0.6 -> 0.08, 0.10, seeds 0 and 1
  // in both rows: paired on the logarithms, the ratio of geometric means sqrt(0.08 * 0.10 / (0.5 * 0.6)).
  const auto& gm = c.claims[0];
  EXPECT_TRUE(gm.has_paper);
  EXPECT_DOUBLE_EQ(gm.paper_from, 0.524);
  EXPECT_DOUBLE_EQ(gm.paper_to, 0.077);
  EXPECT_EQ(gm.expect, -1);
  EXPECT_TRUE(gm.inf.diff.paired);
  EXPECT_NEAR(gm.inf.effect, std::sqrt(0.08 * 0.10 / (0.5 * 0.6)), 1e-12);
  EXPECT_NEAR(gm.inf.paper_effect, 0.077 / 0.524, 1e-12);
  EXPECT_NEAR(gm.inf.effect_share, -1.8121704664881824 / std::log(0.077 / 0.524), 1e-9);
  EXPECT_NEAR(gm.inf.p, 0.007170128434203718, 1e-9);
  EXPECT_NEAR(gm.inf.q, 0.02868051, 1e-7);  // BH over the four claims with runs
  EXPECT_EQ(gm.verdict(), "reproduced");
  // (d) -> (h) slow: 0.40, 0.42 -> 0.24, 0.26 in the expected direction, p 0.020, q 0.040.
  EXPECT_FALSE(c.claims[1].has_paper);
  EXPECT_NEAR(c.claims[1].inf.q, 0.0401644, 1e-6);
  EXPECT_EQ(c.claims[1].verdict(), "reproduced");
  // (d) -> (h) fast 1.65 -> 1.15 against a paper that says it rises: p 0.128, q 0.171: undecided.
  EXPECT_NEAR(c.claims[2].inf.p, 0.1282342590463365, 1e-9);
  EXPECT_EQ(c.claims[2].verdict(), "undecided");
  // No such metric recorded: pending.
  EXPECT_EQ(c.claims[3].a.n, 0);
  EXPECT_EQ(c.claims[3].verdict(), "pending");
  // An accuracy is tested on its values: 0.90, 0.92 -> 0.96, 0.94, +4 points, t = 2 on 1 degree of freedom.
  EXPECT_FALSE(c.claims[4].inf.log_scale);
  EXPECT_NEAR(c.claims[4].inf.effect, 0.04, 1e-12);
  EXPECT_NEAR(c.claims[4].inf.p, 0.2951672353008672, 1e-9);
  EXPECT_EQ(c.claims[4].verdict(), "undecided");
  EXPECT_EQ(c.count("reproduced"), 2);
  EXPECT_EQ(c.count("undecided"), 2);
  const std::string board = report::render_scoreboard({c});
  EXPECT_NE(board.find("**Diagnostics: this project's hypotheses about its own benchmark: 5 comparisons: 2 reproduced, 0 reversed, "
                       "0 equivalent, 2 undecided (0 of them mixed runs), 1 pending.**"),
            std::string::npos) << board;
  EXPECT_NE(board.find("| GM beats L2 | static.mean | (a) Chamfer-L2 (baseline) | (d) Chamfer-GM | 0.5240 \u2192 0.0770 (\u221285%) |"),
            std::string::npos) << board;
  EXPECT_NE(board.find("| \u221284% ["), std::string::npos) << board;
  EXPECT_NE(board.find("| paired, log | 0.007 | 0.029 | **reproduced** |"), std::string::npos) << board;
  // Before any report the store has no claims table, and exporting the claims reads 0 rows without making one.
  {
    std::ostringstream none;
    EXPECT_EQ(store::Store(db).export_claims(none, "csv"), 0u);
    EXPECT_EQ(none.str(), "");
  }
  // The sweep's own report names the claims it shows; the report over every sweep writes the scoreboard.
  const auto files = report::write_reports(db, "", {"md"}, d / "out");
  ASSERT_TRUE(fs::exists(d / "out" / "paper.md"));
  EXPECT_EQ(read_file(d / "out" / "paper.md"), board);
  const std::string own = read_file(d / "out" / "fixed.md");
  EXPECT_NE(own.find("Sweep `fixed`: 5 claims: 2 reproduced, 0 reversed, 0 equivalent, 2 undecided (0 of them mixed runs), 1 pending."),
            std::string::npos) << own;
  // The store's table `claims` holds what the report decided, one row per claim, for plain SQL (a
  // connection without motionlab's functions, as pandas opens the file), and `export_claims` the same rows.
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open_v2(db.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
    sqlite3_stmt* q = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(raw, "SELECT claim, metric, from_row, expect, paper_from, effect, p, q, verdict, runs_from "
                                      "FROM claims WHERE sweep = 'fixed' ORDER BY ord", -1, &q, nullptr), SQLITE_OK);
    std::vector<std::string> verdicts;
    for (std::size_t i = 0; sqlite3_step(q) == SQLITE_ROW; ++i) {
      ASSERT_LT(i, c.claims.size());
      const auto& want = c.claims[i];
      EXPECT_EQ(reinterpret_cast<const char*>(sqlite3_column_text(q, 0)), want.text);
      EXPECT_EQ(reinterpret_cast<const char*>(sqlite3_column_text(q, 1)), want.metric);
      EXPECT_EQ(reinterpret_cast<const char*>(sqlite3_column_text(q, 2)), want.from);
      EXPECT_EQ(sqlite3_column_type(q, 3) == SQLITE_NULL, want.expect == 0) << i;
      EXPECT_EQ(sqlite3_column_type(q, 4) == SQLITE_NULL, !want.has_paper) << i;
      EXPECT_DOUBLE_EQ(sqlite3_column_double(q, 5), want.inf.effect);
      EXPECT_DOUBLE_EQ(sqlite3_column_double(q, 6), want.inf.p);
      EXPECT_DOUBLE_EQ(sqlite3_column_double(q, 7), want.inf.q);
      EXPECT_EQ(sqlite3_column_int(q, 9), want.inf.n_from);
      verdicts.push_back(reinterpret_cast<const char*>(sqlite3_column_text(q, 8)));
    }
    sqlite3_finalize(q);
    // The table came with the report, not with a schema version: an older build (schema 5) still opens
    // this store, so a sweep it runs is not locked out by a newer build's report.
    ASSERT_EQ(sqlite3_prepare_v2(raw, "PRAGMA user_version", -1, &q, nullptr), SQLITE_OK);
    ASSERT_EQ(sqlite3_step(q), SQLITE_ROW);
    EXPECT_EQ(sqlite3_column_int(q, 0), 5);
    sqlite3_finalize(q);
    sqlite3_close(raw);
    EXPECT_EQ(verdicts, (std::vector<std::string>{"reproduced", "reproduced", "undecided", "pending", "undecided"}));
    std::ostringstream csv;
    EXPECT_EQ(store::Store(db).export_claims(csv, "csv", "fixed"), 5u);
    EXPECT_EQ(csv.str().rfind("sweep,ord,claim,kind,from_row,to_row,metric,expect,paper_from,", 0), 0u) << csv.str();
    EXPECT_NE(csv.str().find("\nfixed,0,GM beats L2,diagnostic,(a) Chamfer-L2 (baseline),(d) Chamfer-GM,static.mean,lower,0.524,"),
              std::string::npos) << csv.str();
  }
  // A second report replaces the sweep's rows rather than adding to them.
  report::write_reports(db, "fixed", {"md"}, d / "out");
  {
    std::ostringstream jl;
    EXPECT_EQ(store::Store(db).export_claims(jl, "jsonl"), 5u);
  }
  // One sweep alone: no scoreboard.
  fs::remove(d / "out" / "paper.md");
  report::write_reports(db, "fixed", {"md"}, d / "out");
  EXPECT_FALSE(fs::exists(d / "out" / "paper.md"));
}

// The floor row (report.calibration: [zero_motion]) is the runs' own zero-motion score of the same cells,
// never "best", with its change to the baseline; PreSegNet's validation accuracy (Table 8) reaches the store
// as presegnet.* metrics.
TEST(Report, ZeroMotionRowAndPreSegNetAccuracyComeFromTheRunsMetrics) {
  test::TempDir d;
  const fs::path db = d / "cal.sqlite";
  store::Store s(db);
  s.upsert_sweep("cal", {{"name", "cal"},
                         {"axes", {{{"kind", "variants"}, {"variants", {{{"label", "A"}}, {{"label", "B"}}}}}}},
                         {"report", {{"columns", {"static.mean", "fast.mean", "presegnet.fg_acc"}}, {"baseline", "A"},
                                     {"calibration", {"zero_motion"}}}}});
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 2; ++k) {
      const std::string id = "c" + std::to_string(r) + std::to_string(k);
      s.add_sweep_run("cal", id, "g" + std::to_string(r), r, r ? "B" : "A", k, nlohmann::json::object());
      d.write(id + "/metrics.json",
              nlohmann::json{{"split", "test"},
                             {"static", {{"count", 10}, {"mean", 0.1 + 0.01 * k}, {"median", 0.0}}},
                             {"fast", {{"count", 10}, {"mean", 2.0 - r}, {"median", 1.0}}},
                             {"zero_motion", {{"static", 0.0}, {"slow", 3.0}, {"fast", 10.0}}},
                             {"training", {{"presegnet", {{"val", {{"bg_acc", 0.9}, {"fg_acc", 0.8 + 0.1 * r}, {"overall_acc", 0.88}}}}}}}}
                  .dump());
      d.write(id + "/status.json", R"({"state": "done"})");
      s.import_run(id, d / id);
    }
  const auto t = report::build_table(db, "cal");
  ASSERT_EQ(t.rows.size(), 3u);
  const auto& zero = t.rows[2];
  EXPECT_TRUE(zero.calibration);
  EXPECT_EQ(zero.label, "Zero motion (no prediction)");
  EXPECT_DOUBLE_EQ(zero.cells[0].mean, 0.0);
  EXPECT_DOUBLE_EQ(zero.cells[1].mean, 10.0);
  EXPECT_NEAR(zero.cells[1].delta, (10.0 - 2.0) / 2.0, 1e-12);
  EXPECT_FALSE(zero.cells[0].best);  // zero motion has no static error, but it is the floor, not a method
  EXPECT_TRUE(t.rows[0].cells[0].best);
  EXPECT_EQ(zero.cells[2].n, 0);
  EXPECT_NEAR(t.rows[1].cells[2].mean, 0.9, 1e-12);
  EXPECT_EQ(t.rows[1].cells[2].n, 2);
  const std::string md = report::render_markdown(t);
  EXPECT_NE(md.find("| Zero motion (no prediction) | - | 0.0000"), std::string::npos) << md;
}

// A seed no better than zero motion (slow and fast both >= 90 % of its zero-motion score) is named under
// the table and beside its row's numbers in the claims; one just below the threshold on fast is not.
TEST(Report, RunsNoBetterThanZeroMotionAreNamedInTheTableAndTheClaims) {
  test::TempDir d;
  const fs::path db = d / "z.sqlite";
  store::Store s(db);
  s.upsert_sweep("z", nlohmann::json::parse(R"({"name": "z",
      "axes": [{"kind": "variants", "variants": [{"label": "A"}, {"label": "B"}]}],
      "report": {"columns": ["slow.mean", "fast.mean"],
                 "claims": [{"claim": "B moves less well", "from": "A", "to": "B", "metric": "slow.mean", "expect": "higher"}]}})"));
  // (row, seed) -> (slow, fast); zero motion scores 3.0 / 10.0 on these cells.
  const std::map<std::pair<int, int>, std::pair<double, double>> err{
      {{0, 0}, {1.0, 3.0}}, {{0, 1}, {1.1, 3.2}}, {{0, 2}, {2.9, 9.6}},  // A seed 2: 0.967 / 0.96 -> at zero
      {{1, 0}, {2.9, 8.8}},                                              // B seed 0: fast 0.88 -> not at zero
      {{1, 1}, {3.0, 9.6}},                                              // B seed 1: 1.0 / 0.96 -> at zero
      {{1, 2}, {3.4, 11.0}}};                                            // B seed 2: worse than zero -> at zero
  for (const auto& [key, e] : err) {
    const auto [r, k] = key;
    const std::string id = "z" + std::to_string(r) + std::to_string(k);
    s.add_sweep_run("z", id, "g" + std::to_string(r), r, r ? "B" : "A", k, nlohmann::json::object());
    d.write(id + "/metrics.json",
            nlohmann::json{{"split", "test"},
                           {"slow", {{"count", 10}, {"mean", e.first}, {"median", 0.0}}},
                           {"fast", {{"count", 10}, {"mean", e.second}, {"median", 0.0}}},
                           {"zero_motion", {{"static", 0.0}, {"slow", 3.0}, {"fast", 10.0}}}}
                .dump());
    d.write(id + "/status.json", R"({"state": "done"})");
    s.import_run(id, d / id);
  }
  const auto t = report::build_table(db, "z");
  ASSERT_EQ(t.rows.size(), 2u);
  EXPECT_EQ(t.rows[0].at_zero_seeds, (std::vector<std::int64_t>{2}));
  EXPECT_EQ(t.rows[1].at_zero_seeds, (std::vector<std::int64_t>{1, 2}));
  const std::string md = report::render_markdown(t);
  EXPECT_NE(md.find("Runs no better than zero motion (slow and fast errors both at least 90 % of the zero predictor's on the "
                    "same cells): A: seed 2; B: seeds 1, 2."),
            std::string::npos)
      << md;
  // The claim counts the collapsed runs of each row (1 of 3, 2 of 3), compares them by Fisher's exact test
  // and tests slow on the runs that moved: B keeps one, so the claim is undecided (collapsed).
  const auto c = report::evaluate_claims(db, "z");
  ASSERT_EQ(c.claims.size(), 1u);
  EXPECT_EQ(c.claims[0].inf.collapsed_from, 1);
  EXPECT_EQ(c.claims[0].inf.collapsed_to, 2);
  EXPECT_EQ(c.claims[0].inf.used_to, 1);
  EXPECT_EQ(c.claims[0].verdict(), "undecided (collapsed)");
  const std::string cm = report::render_claims_markdown(c, false);
  EXPECT_NE(cm.find("| 1/3 \u2192 2/3 (Fisher p 1.00) |"), std::string::npos) << cm;
  EXPECT_NE(cm.find("undecided (collapsed: fewer than two runs moved in a row; 1/3 \u2192 2/3)"), std::string::npos) << cm;
}

// Runs that record static_far and eval_noise: the table shows the static error away from motion beside the
// static mean, each static claim gets a diagnostic companion on it, and the header names the evaluation
// noise (median run) and the recipe's deviation (the L1 start) with the rows that have it.
TEST(Report, StaticFarCompanionClaimsRecipeAndEvaluationNoise) {
  test::TempDir d;
  const fs::path db = d / "f.sqlite";
  store::Store s(db);
  s.upsert_sweep("f", nlohmann::json::parse(R"({"name": "f",
      "axes": [{"kind": "variants", "variants": [{"label": "A"}, {"label": "B"}]}],
      "report": {"columns": ["static.mean", "slow.mean"], "claim_kind": "paper",
                 "claims": [{"claim": "B is stiller", "from": "A", "to": "B", "metric": "static.mean", "expect": "lower"},
                            {"claim": "B moves better", "from": "A", "to": "B", "metric": "slow.mean", "expect": "lower"}]}})"));
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 3; ++k) {
      const std::string id = "f" + std::to_string(r) + std::to_string(k);
      const nlohmann::json cfg = r ? nlohmann::json{{"loss", {{"penalty_warmup_epochs", 2}}}} : nlohmann::json::object();
      s.add_sweep_run("f", id, "g" + std::to_string(r), r, r ? "B" : "A", k, cfg);
      const double x = 1.0 + 0.1 * k - 0.3 * r;
      d.write(id + "/metrics.json",
              nlohmann::json{{"split", "test"},
                             {"static", {{"count", 100}, {"mean", 0.05 * x}, {"median", 0.0}}},
                             {"static_far", {{"count", 80}, {"mean", 0.01 * x}, {"median", 0.0}}},
                             {"slow", {{"count", 10}, {"mean", x}, {"median", 0.0}}},
                             {"eval_noise", {{"scenes", 60}, {"static", 0.01 * (k + 1)}, {"static_far", 0.02}, {"slow", 0.03}}}}
                  .dump());
      d.write(id + "/status.json", R"({"state": "done"})");
      s.import_run(id, d / id);
    }
  const auto t = report::build_table(db, "f");
  EXPECT_EQ(t.columns, (std::vector<std::string>{"static.mean", "static_far.mean", "slow.mean"}));
  const std::string md = report::render_markdown(t);
  EXPECT_NE(md.find("| Static mean | paper | Static >1 m from motion | paper | Slow mean |"), std::string::npos) << md;
  EXPECT_NE(md.find("Recipe: deviates from the paper's in its first 2 epochs on the L1 penalty before the configured one "
                    "(loss.penalty_warmup_epochs, a start off zero motion) in rows B."),
            std::string::npos) << md;
  EXPECT_NE(md.find("Evaluation noise (the relative std of each mean over a bootstrap of the 60 test scenes; median run): "
                    "static 2.0 %, static >1 m from motion 2.0 %, slow 3.0 %."),
            std::string::npos) << md;
  const auto c = report::evaluate_claims(db, "f");
  ASSERT_EQ(c.claims.size(), 3u);
  EXPECT_EQ(c.claims[0].metric, "static.mean");
  EXPECT_EQ(c.claims[1].metric, "static_far.mean");
  EXPECT_EQ(c.claims[1].kind, "diagnostic");
  EXPECT_EQ(c.claims[1].expect, -1);
  EXPECT_EQ(c.claims[0].kind, "paper");
  EXPECT_EQ(c.claims[2].metric, "slow.mean");
  EXPECT_EQ(c.claims[1].inf.used_from, 3);
  // Without static_far in the runs (every archived run), no column and no companion: reports read as before.
  store::Store s2(d / "g.sqlite");
  s2.upsert_sweep("f", s.sweep_spec("f"));
  for (int r = 0; r < 2; ++r) {
    const std::string id = "h" + std::to_string(r);
    s2.add_sweep_run("f", id, "g" + std::to_string(r), r, r ? "B" : "A", 0, nlohmann::json::object());
    d.write(id + "/metrics.json", R"({"split": "test", "static": {"count": 1, "mean": 0.1, "median": 0.1}})");
    d.write(id + "/status.json", R"({"state": "done"})");
    s2.import_run(id, d / id);
  }
  EXPECT_EQ(report::build_table(d / "g.sqlite", "f").columns, (std::vector<std::string>{"static.mean", "slow.mean"}));
  EXPECT_EQ(report::evaluate_claims(d / "g.sqlite", "f").claims.size(), 2u);
}

// Runs whose metrics carry per-scene sums: each claim's change is recomputed on draws of the scenes shared by
// both rows' runs (the store keeps the sums per run, version and split), and the claims section says how
// large that noise is against the seeds'. Row B is row A at 0.6 on every scene plus a scene-dependent
// part, so the noise is there but far below the pooled means' own.
TEST(Report, ClaimsCarryTheEvaluationNoiseOfTheirChange) {
  test::TempDir d;
  const fs::path db = d / "n.sqlite";
  store::Store s(db);
  s.upsert_sweep("n", nlohmann::json::parse(R"({"name": "n",
      "axes": [{"kind": "variants", "variants": [{"label": "A"}, {"label": "B"}]}],
      "report": {"columns": ["slow.mean"], "claims": [{"claim": "B moves better", "from": "A", "to": "B", "metric": "slow.mean", "expect": "lower"}]}})"));
  std::vector<std::vector<store::SceneSumRow>> rows[2];
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 3; ++k) {
      const std::string id = "n" + std::to_string(r) + std::to_string(k);
      s.add_sweep_run("n", id, "g" + std::to_string(r), r, r ? "B" : "A", k, nlohmann::json::object());
      nlohmann::json scenes = nlohmann::json::array();
      std::vector<store::SceneSumRow> mine;
      double sum = 0, count = 0;
      for (int sc = 0; sc < 6; ++sc) {
        const double n = 10 + 3 * sc, base = (1 + 0.5 * sc + 0.1 * k) * n;
        const double e = r ? 0.6 * base + 0.05 * n * (sc % 3) : base;
        scenes.push_back({sc, 0, e, 0, 0, 0, n, 0, 0});
        store::SceneSumRow x;
        x.scene = sc, x.sum[1] = e, x.count[1] = n;
        mine.push_back(x);
        sum += e, count += n;
      }
      rows[r].push_back(mine);
      d.write(id + "/metrics.json", nlohmann::json{{"split", "test"},
                                                   {"slow", {{"count", count}, {"mean", sum / count}, {"median", 0.0}}},
                                                   {"scene_sums", {{"groups", {"static", "slow", "fast", "static_far"}}, {"scenes", scenes}}}}
                                        .dump());
      d.write(id + "/status.json", R"({"state": "done"})");
      s.import_run(id, d / id);
      EXPECT_EQ(s.scene_sums(id, "no such version", "test").size(), 0u);  // another version: none
    }
  const auto c = report::evaluate_claims(db, "n");
  ASSERT_EQ(c.claims.size(), 1u);
  const auto& x = c.claims[0];
  ASSERT_TRUE(x.scene.present);
  EXPECT_EQ(x.scene.scenes, 6u);
  EXPECT_NEAR(x.scene.sd, report::scene_noise_of_change(rows[0], rows[1], 1, true).sd, 1e-12);
  EXPECT_GT(x.scene.sd, 0.0);
  const std::string md = report::render_claims_markdown(c, false);
  char want[64];
  std::snprintf(want, sizeof want, "slow %.2f [", x.scene.sd / x.inf.diff.se);
  EXPECT_NE(md.find("bootstrap draws of the split's 6 scenes"), std::string::npos) << md;
  EXPECT_NE(md.find(want), std::string::npos) << md;
  // Re-importing a run replaces its sums, not adds to them.
  s.import_run("n00", d / "n00");
  EXPECT_NEAR(report::evaluate_claims(db, "n").claims[0].scene.sd, x.scene.sd, 1e-12);
}

// Claims whose rows mix code versions are undecided (mixed runs) unless mixing is allowed; the scoreboard
// keeps the paper's own claims apart, counts a comparison of the same runs once, and takes its q-values
// over each kind of claim across sweeps.
TEST(Report, MixedRunsKindsAndRepeatedComparisons) {
  test::TempDir d;
  const fs::path db = d / "m.sqlite";
  store::Store s(db);
  const auto spec = [](const std::string& name, const std::string& kind) {
    return nlohmann::json::parse(R"({"name": ")" + name + R"(", "axes": [{"kind": "variants", "variants": [{"label": "A"}, {"label": "B"}]}],
      "report": {"columns": ["static.mean"], "claim_kind": ")" + kind + R"(",
                 "claims": [{"claim": "B is lower", "from": "A", "to": "B", "metric": "static.mean", "expect": "lower"}]}})");
  };
  s.upsert_sweep("one", spec("one", "paper"));
  s.upsert_sweep("two", spec("two", "paper"));
  const double v[2][3] = {{0.50, 0.55, 0.60}, {0.20, 0.22, 0.25}};
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < 3; ++k) {
      const std::string id = std::string(r ? "B" : "A") + std::to_string(k);
      for (const char* sw : {"one", "two"}) s.add_sweep_run(sw, id, id, r, r ? "B" : "A", k, nlohmann::json::object());
      d.write(id + "/metrics.json", nlohmann::json{{"split", "test"}, {"static", {{"count", 10}, {"mean", v[r][k]}, {"median", 0.0}}}}.dump());
      // Row B's seed 2 comes from another code version.
      const std::string version = r == 1 && k == 2 ? "bbbbbbbbbbbb" : "aaaaaaaaaaaa";
      d.write(id + "/status.json", R"({"state": "done", "provenance": {"code_version": ")" + version + R"("}})");
      s.import_run(id, d / id);
    }
  const auto c = report::evaluate_claims(db, "one");
  ASSERT_EQ(c.claims.size(), 1u);
  EXPECT_EQ(c.claims[0].kind, "paper");
  EXPECT_EQ(c.claims[0].inf.mixed, (std::vector<std::string>{"code versions"}));
  EXPECT_FALSE(c.claims[0].inf.diff.paired);
  EXPECT_EQ(c.claims[0].verdict(), "undecided (mixed runs)");
  EXPECT_EQ(c.claims[0].inf.verdict_if_allowed, "reproduced");
  EXPECT_EQ(report::evaluate_claims(db, "one", {true}).claims[0].verdict(), "reproduced");
  const std::string board = report::render_scoreboard({c, report::evaluate_claims(db, "two")});
  EXPECT_NE(board.find("**The paper's own claims (its Tables 1, 2, 6, 7, 8 and 9): 1 comparisons: 0 reproduced, 0 reversed, 0 equivalent, "
                       "1 undecided (1 of them mixed runs), 0 pending.**"),
            std::string::npos) << board;
  EXPECT_NE(board.find("same comparison as `one`: B is lower (static.mean)"), std::string::npos) << board;
  EXPECT_NE(board.find("| paper | 0 (+1 repeated) |"), std::string::npos) << board;
  EXPECT_EQ(board.find("Diagnostics:"), std::string::npos) << board;
}

TEST(Report, UnknownSweepOrFormatIsAnError) {
  test::TempDir d;
  const auto db = fixed_db(d);
  EXPECT_NE(test::input_error_of([&] { report::build_table(db, "nope"); }).find("no sweep named 'nope'"), std::string::npos);
  EXPECT_NE(test::input_error_of([&] { report::write_reports(db, "fixed", {"pdf"}, d / "out"); }).find("unknown format 'pdf'"),
            std::string::npos);
  EXPECT_NE(test::input_error_of([&] { report::build_table(d / "missing.sqlite", "x"); }).find("no results database"),
            std::string::npos);
}

TEST(Report, FigureScriptsCarryTheRowsCurvesAndMotionFields) {
  test::TempDir d;
  const auto db = fixed_db(d);
  const auto t = report::build_table(db, "fixed");
  const auto scripts = report::figure_scripts(db, t);
  std::map<std::string, std::string> by;
  for (const auto& [n, sc] : scripts) by[n] = sc;
  ASSERT_EQ(scripts.size(), 4u);  // bars, curves, bev_row1, bev_row3 (row 2 has no figure data)
  ASSERT_TRUE(by.count("bars") && by.count("curves") && by.count("bev_row1") && by.count("bev_row3"));
  // Bars: the three error columns (not fg_acc), one line per row: label, mean, std, paper, 0.
  EXPECT_EQ(datablock_lines(by["bars"], "$bars0"), 3);
  EXPECT_EQ(datablock_lines(by["bars"], "$bars3"), -1);
  EXPECT_NE(by["bars"].find("\"(a)\" 0.55 0.0707107 0.524 0"), std::string::npos) << by["bars"];
  EXPECT_NE(by["bars"].find("\"(h)\" 0.04 0 0.039 0"), std::string::npos);
  // Curves: three epochs of every row's first seed.
  for (int k = 0; k < 3; ++k) EXPECT_EQ(datablock_lines(by["curves"], "$c0_" + std::to_string(k)), 3);
  // Motion field: 100 occupied cells; of the 25 arrow cells, GT FG moving in i < 13 (i = 8, 10, 12) -> 15,
  // predicted FG moving in j < 13 -> 15; no BG motion.
  const auto& bev = by["bev_row1"];
  EXPECT_EQ(datablock_lines(bev, "$occ"), 100);
  EXPECT_EQ(datablock_lines(bev, "$gt_fg"), 15);
  EXPECT_EQ(datablock_lines(bev, "$pred_fg"), 15);
  EXPECT_EQ(datablock_lines(bev, "$gt_bg"), 0);
  EXPECT_NE(bev.find("-1.125 -1.125 1.2 -0.4"), std::string::npos);  // cell (8, 8): centre -3.25 + 8.5 * 0.25
}

TEST(Report, FiguresAreRenderedAsPngAndSvgAndLinkedFromTheReports) {
  const std::string gnuplot = report::find_gnuplot();
  if (gnuplot.empty()) GTEST_SKIP() << "gnuplot not installed";
  test::TempDir d;
  const auto db = fixed_db(d);
  const auto files = report::write_reports(db, "fixed", {"md", "html"}, d / "out", gnuplot);
  ASSERT_EQ(files.size(), 2u + 4u);
  EXPECT_EQ(files[0].filename(), "fixed.md");
  for (const char* n : {"bars", "curves", "bev_row1", "bev_row3"}) {
    const fs::path png = d / "out" / "figures" / "fixed" / (std::string(n) + ".png");
    ASSERT_TRUE(fs::exists(png)) << png;
    const std::string bytes = read_file(png);
    ASSERT_GT(bytes.size(), 1000u);
    EXPECT_EQ(bytes.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
    const auto be32 = [&](std::size_t at) {
      return (unsigned(std::uint8_t(bytes[at])) << 24) | (unsigned(std::uint8_t(bytes[at + 1])) << 16) |
             (unsigned(std::uint8_t(bytes[at + 2])) << 8) | unsigned(std::uint8_t(bytes[at + 3]));
    };
    if (std::string(n).rfind("bev", 0) == 0) {
      EXPECT_EQ(be32(16), 1200u);
      EXPECT_EQ(be32(20), 620u);
    }
    EXPECT_TRUE(fs::exists(png.parent_path() / (std::string(n) + ".svg")));
    EXPECT_TRUE(fs::exists(png.parent_path() / (std::string(n) + ".gp")));
  }
  const std::string md = read_file(d / "out" / "fixed.md"), html = read_file(d / "out" / "fixed.html");
  EXPECT_NE(md.find("![bev_row1](figures/fixed/bev_row1.png)"), std::string::npos);
  EXPECT_EQ(html.find("<?xml"), std::string::npos);  // inlined without the prolog
  std::size_t svgs = 0;
  for (auto at = html.find("<svg"); at != std::string::npos; at = html.find("<svg", at + 1)) ++svgs;
  EXPECT_EQ(svgs, 4u + 4u);  // the table's own bar charts (one per column) and the four figures
  // A failing gnuplot: an error naming the script, the earlier figures kept, no temporary folder left.
  const auto before = read_file(d / "out" / "figures" / "fixed" / "bars.png");
  try {
    report::write_reports(db, "fixed", {"md"}, d / "out", "/bin/false");
    ADD_FAILURE() << "no error";
  } catch (const RuntimeFailure& e) {
    EXPECT_NE(std::string(e.what()).find("bars.gp"), std::string::npos) << e.what();
  }
  EXPECT_EQ(read_file(d / "out" / "figures" / "fixed" / "bars.png"), before);
  EXPECT_EQ(std::distance(fs::directory_iterator(d / "out" / "figures"), fs::directory_iterator{}), 1);
}


TEST(Report, Base64MatchesTheRfcVectors) {
  EXPECT_EQ(report::base64(""), "");
  EXPECT_EQ(report::base64("f"), "Zg==");
  EXPECT_EQ(report::base64("fo"), "Zm8=");
  EXPECT_EQ(report::base64("foo"), "Zm9v");
  EXPECT_EQ(report::base64("foob"), "Zm9vYg==");
  EXPECT_EQ(report::base64("fooba"), "Zm9vYmE=");
  EXPECT_EQ(report::base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(report::base64(std::string("\xff\x00\x10", 3)), "/wAQ");
}

