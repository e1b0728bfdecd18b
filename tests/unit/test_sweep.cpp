// Sweep specs (expansion and rejections), the results store (schema versions, atomic claims, idempotent
// imports, group statistics) and the report writers (golden files on a fixed database).
#include <gtest/gtest.h>

#include <sqlite3.h>

#include <cstdlib>
#include <set>

#include "core/config/experiment.hpp"
#include "core/error.hpp"
#include "core/fs.hpp"
#include "report/report.hpp"
#include "store/store.hpp"
#include "support/testing.hpp"
#include "sweep/spec.hpp"

using namespace motionlab;
namespace fs = std::filesystem;

namespace {

const fs::path kBase = fs::path(MOTIONLAB_SOURCE_DIR) / "experiments/tiny/selfmotion_ng.yaml";

std::string spec_text(const std::string& body) { return "name: t\nbase: " + kBase.string() + "\n" + body; }

}  // namespace

TEST(SweepSpec, GridZipVariantsSeedsAndExclusionsExpandToTheExpectedRuns) {
  test::TempDir d;
  d.write("s.yaml", spec_text(R"(
axes:
  - variants:
      - {label: "(a) L2", set: {loss.preset: chamfer_l2}, reference: {static: 0.5}}
      - {label: "(h) RCCD + smooth", set: {loss.preset: rccd_smooth}}
  - grid: {loss.phi: [0.005, 0.02], train.batch_size: [2, 4]}
  - zip: {train.lr: [0.001, 0.002], train.epochs: [2, 3]}
    when: {loss.preset: rccd_smooth}
seeds: [0, 1]
exclude:
  - {loss.phi: 0.02, train.batch_size: 4}
)"));
  const auto spec = sweep::read_sweep(d / "s.yaml");
  const auto jobs = sweep::expand(spec);
  // Rows: (a) x 4 grid points - 1 excluded = 3; (h) x 4 grid - 1 excluded = 3, x 2 zip = 6; x 2 seeds.
  ASSERT_EQ(jobs.size(), (3u + 6u) * 2u);
  std::set<std::string> ids;
  for (const auto& j : jobs) ids.insert(j.experiment.run_id);
  EXPECT_EQ(ids.size(), jobs.size());
  // Each run id is exactly that of the base config with the row's overrides.
  const auto expect_id = [&](std::vector<std::string> ov) { return config::resolve_experiment(kBase, ov).run_id; };
  EXPECT_EQ(jobs[0].experiment.run_id,
            expect_id({"loss.preset=chamfer_l2", "loss.phi=0.005", "train.batch_size=2", "seed=0"}));
  EXPECT_EQ(jobs[0].label, "(a) L2 / loss.phi=0.005 / train.batch_size=2");
  EXPECT_EQ(jobs[0].reference["static"], 0.5);
  EXPECT_EQ(jobs[1].seed, 1);
  EXPECT_EQ(jobs[1].experiment.group_id, jobs[0].experiment.group_id);
  const auto& last = jobs.back();
  EXPECT_EQ(last.experiment.run_id, expect_id({"loss.preset=rccd_smooth", "loss.phi=0.02", "train.batch_size=2",
                                               "train.lr=0.002", "train.epochs=3", "seed=1"}));
  EXPECT_EQ(last.label, "(h) RCCD + smooth / loss.phi=0.02 / train.batch_size=2 / train.lr=0.002, train.epochs=3");
  for (const auto& j : jobs) EXPECT_FALSE(j.assignment["loss.phi"] == 0.02 && j.assignment["train.batch_size"] == 4);
}

TEST(SweepSpec, ARowThatSetsItsSeedRunsOnceWithIt) {
  test::TempDir d;
  d.write("s.yaml", spec_text("axes:\n  - variants:\n      - {label: a}\n      - {label: b, set: {seed: 5}}\nseeds: [0, 1]\n"));
  const auto jobs = sweep::expand(sweep::read_sweep(d / "s.yaml"));
  ASSERT_EQ(jobs.size(), 3u);
  EXPECT_EQ(jobs[2].seed, 5);
  EXPECT_EQ(jobs[2].experiment.config.seed, 5);
}

TEST(SweepSpec, MalformedSpecsNameTheFileLineAndKey) {
  test::TempDir d;
  const std::vector<std::pair<std::string, std::string>> cases{
      {"axes:\n  - grdi: {loss.phi: [1]}\n", "s.yaml:4: axes[0].grdi: unknown key"},
      {"axes:\n  - zip: {loss.phi: [1, 2], train.lr: [0.1]}\n", "axes[0].zip.train.lr: has 1 values, the other zipped keys 2"},
      {"axes:\n  - grid: {loss.phi: []}\n", "axes[0].grid.loss.phi: expected a non-empty list"},
      {"axes:\n  - variants:\n      - {label: x}\n      - {label: x}\n", "duplicate label 'x'"},
      {"seeds: [a]\n", "seeds: 'a' is not a seed"},
      {"axes:\n  - grid: {loss.phii: [1]}\n", "loss.phii"},
      {"colour: red\n", "colour: unknown key"},
  };
  for (const auto& [body, want] : cases) {
    d.write("s.yaml", spec_text(body));
    const std::string err = test::input_error_of([&] { sweep::expand(sweep::read_sweep(d / "s.yaml")); });
    EXPECT_NE(err.find(want), std::string::npos) << "got: " << err << "\nwant: " << want;
    EXPECT_NE(err.find("s.yaml"), std::string::npos) << err;
  }
}

TEST(Store, ClaimsAreExclusiveImportsIdempotentAndNewerSchemasRefused) {
  test::TempDir d;
  const fs::path db = d / "r.sqlite";
  {
    store::Store a(db), b(db);
    a.upsert_sweep("s", nlohmann::json{{"name", "s"}});
    for (int i = 0; i < 3; ++i) a.add_sweep_run("s", "run" + std::to_string(i), "g", i, "row", 0, nlohmann::json::object());
    std::set<std::string> got;
    for (int i = 0; i < 3; ++i) {
      auto x = (i % 2 ? a : b).claim("s", "w" + std::to_string(i), store::now_seconds(), 60, false, 2);
      ASSERT_TRUE(x);
      got.insert(*x);
    }
    EXPECT_EQ(got.size(), 3u);
    EXPECT_FALSE(a.claim("s", "w9", store::now_seconds(), 60, false, 2));
    // A lease without heartbeat for longer than stale_s is taken over.
    EXPECT_TRUE(b.claim("s", "w9", store::now_seconds() + 120, 60, false, 2));
    d.write("run/metrics.json", R"({"split": "test", "static": {"count": 5, "mean": 0.1, "median": 0.0},
      "slow": {"count": 2, "mean": 0.5, "median": 0.4}, "fast": {"count": 1, "mean": 2.0, "median": 2.0},
      "val": {"static": {"count": 1, "mean": 0.2, "median": 0.2}}})");
    d.write("run/status.json", R"({"state": "done"})");
    d.write("run/train.jsonl", "{\"stage\": \"motion\", \"epoch\": 1, \"loss\": 0.5, \"terms\": {\"static\": 0.1}}\n");
    a.import_run("run0", d / "run");
    a.import_run("run0", d / "run");
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(a.handle(), "SELECT COUNT(*) FROM metrics WHERE run_id = 'run0'", -1, &s, nullptr);
    sqlite3_step(s);
    EXPECT_EQ(sqlite3_column_int(s, 0), 9 + 3);
    sqlite3_finalize(s);
    EXPECT_EQ(a.run("run0")->state, "done");
    const auto stats = a.group_stats("test");
    ASSERT_FALSE(stats.empty());
    sqlite3_exec(a.handle(), "PRAGMA user_version = 7", nullptr, nullptr, nullptr);
  }
  EXPECT_NE(test::input_error_of([&] { store::Store c(db); }).find("schema version 7 is newer"), std::string::npos);
  d.write("junk.sqlite", "this is not a database at all, not even close.........................................");
  EXPECT_NE(test::input_error_of([&] { store::Store c(d / "junk.sqlite"); }).find("junk.sqlite"), std::string::npos);
}

namespace {

// A fixed database: a sweep of three rows, two seeds each, known metrics.
fs::path fixed_db(const test::TempDir& d) {
  const fs::path db = d / "fixed.sqlite";
  store::Store s(db);
  const nlohmann::json spec = {
      {"name", "fixed"},
      {"title", "Fixed ablation"},
      {"axes", {{{"kind", "variants"},
                 {"variants",
                  {{{"label", "(a) Chamfer-L2 (baseline)"}, {"reference", {{"static", 0.524}, {"slow", 0.824}, {"fast", 2.274}}}},
                   {{"label", "(d) Chamfer-GM"}, {"reference", {{"static", 0.077}, {"slow", 0.406}, {"fast", 1.662}}}},
                   {{"label", "(h) RCCD + smooth"}, {"reference", {{"static", 0.039}}}}}}}}},
      {"report", {{"columns", {"static.mean", "slow.mean", "fast.mean", "fg_acc"}}, {"baseline", "(a) Chamfer-L2 (baseline)"}}}};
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
      s.import_run(id, d / id);
    }
  return db;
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
  EXPECT_TRUE(t.rows[2].cells[0].best);
  EXPECT_TRUE(t.rows[2].cells[3].best);  // accuracy: the highest is best
  check_golden(report::render_markdown(t), "fixed.md");
  check_golden(report::render_latex(t), "fixed.tex");
  check_golden(report::render_html(t), "fixed.html");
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

TEST(Report, UnknownSweepOrFormatIsAnError) {
  test::TempDir d;
  const auto db = fixed_db(d);
  EXPECT_NE(test::input_error_of([&] { report::build_table(db, "nope"); }).find("no sweep named 'nope'"), std::string::npos);
  EXPECT_NE(test::input_error_of([&] { report::write_reports(db, "fixed", {"pdf"}, d / "out"); }).find("unknown format 'pdf'"),
            std::string::npos);
  EXPECT_NE(test::input_error_of([&] { report::build_table(d / "missing.sqlite", "x"); }).find("no results database"),
            std::string::npos);
}
