// Sweep specs (expansion and rejections), the results store (schema versions, atomic claims, idempotent
// imports, group statistics) and the report writers (golden files on a fixed database).
#include <gtest/gtest.h>

#include <sqlite3.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <map>
#include <set>

#include "core/config/experiment.hpp"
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
      // Found by fuzz_sweep_spec: invalid UTF-8 escaped as a JSON type error; a mapping where a name goes
      // escaped as a YAML conversion error.
      {"title: \"caf\xe9\"\n", "s.yaml:3: invalid UTF-8 at byte"},
      {"title: {a: 1}\n", "s.yaml:3: bad conversion"},
      // Claims name rows of the sweep, one direction, known keys.
      {"axes:\n  - variants: [{label: a}, {label: b}]\nreport:\n  claims:\n    - {claim: x, from: a, to: c, metric: slow.mean}\n",
       "report.claims[0].to: no row 'c' in the sweep (rows: 'a', 'b')"},
      {"axes:\n  - variants: [{label: a}, {label: b}]\nreport:\n  claims:\n    - {claim: x, from: a, to: b, metrics: [slow.mean, fast.mean], paper: {from: 1, to: 2}}\n",
       "report.claims[0].paper: paper numbers need a single metric"},
      {"axes:\n  - variants: [{label: a}, {label: b}]\nreport:\n  claims:\n    - {claim: x, from: a, to: b, metric: slow.mean, expect: smaller}\n",
       "report.claims[0].expect: expected lower or higher"},
      {"axes:\n  - variants: [{label: a}, {label: b}]\nreport:\n  claims:\n    - {claim: x, from: a, to: b, metric: slow.mean, paper: {from: 1, to: 2}, expect: lower}\n",
       "report.claims[0].expect: disagrees with the paper's numbers"},
      {"axes:\n  - variants: [{label: a}, {label: b}]\nreport:\n  claims:\n    - {claim: x, from: a, to: b, metric: slow.mean, when: now}\n",
       "report.claims[0].when: unknown key"},
      {"axes:\n  - variants: [{label: a}, {label: b}]\nreport:\n  claims:\n    - {claim: x, from: a, to: b, metric: slow.mean, expect: lower, margin: 10}\n",
       "report.claims[0].margin: expected a fraction in (0, 1)"},
      {"axes:\n  - variants: [{label: a}, {label: b}]\nreport:\n  claims:\n    - {claim: x, from: a, to: b, metric: slow.mean, expect: lower, kind: mine}\n",
       "report.claims[0].kind: expected paper, diagnostic or demo"},
      {"axes:\n  - variants: [{label: a}, {label: b}]\nreport:\n  claim_kind: table\n  claims:\n    - {claim: x, from: a, to: b, metric: slow.mean, expect: lower}\n",
       "report.claim_kind: expected paper, diagnostic or demo"},
      {"axes:\n  - variants: [{label: a}, {label: b}]\nreport:\n  claims:\n    - {claim: x, from: a, to: a, metric: slow.mean}\n",
       "report.claims[0].to: the same row as from"},
      {"axes:\n  - variants: [{label: a}, {label: b}]\nreport:\n  claims:\n    - {claim: x, from: a, to: b}\n",
       "report.claims[0].metric: exactly one of metric, metrics"},
  };
  for (const auto& [body, want] : cases) {
    d.write("s.yaml", spec_text(body));
    const std::string err = test::input_error_of([&] { sweep::expand(sweep::read_sweep(d / "s.yaml")); });
    EXPECT_NE(err.find(want), std::string::npos) << "got: " << err << "\nwant: " << want;
    EXPECT_NE(err.find("s.yaml"), std::string::npos) << err;
  }
  // Found by fuzz_sweep_spec: a base name longer than the system allows escaped as a filesystem_error.
  d.write("s.yaml", "name: t\nbase: " + std::string(300, 'b') + ".yaml\n");
  const std::string err = test::input_error_of([&] { sweep::expand(sweep::read_sweep(d / "s.yaml")); });
  EXPECT_NE(err.find("File name too long"), std::string::npos) << err;
}

// What a user runs as it is: every spec under sweeps/ expands (its base, overrides and rows resolve), its runs
// are distinct experiments, its report baseline names one of its rows, and no two specs share a name (they
// would share their rows in the store). Every experiments/<profile>/<method>.yaml resolves too.
TEST(SweepSpec, EveryCommittedSpecAndExperimentLoads) {
  const fs::path root(MOTIONLAB_SOURCE_DIR);
  std::map<std::string, fs::path> names;
  int specs = 0;
  for (const auto& e : fs::recursive_directory_iterator(root / "sweeps")) {
    if (e.path().extension() != ".yaml") continue;
    ++specs;
    SCOPED_TRACE(e.path().string());
    sweep::SweepSpec spec;
    std::vector<sweep::Job> jobs;
    ASSERT_NO_THROW({
      spec = sweep::read_sweep(e.path());
      jobs = sweep::expand(spec);
    });
    ASSERT_FALSE(jobs.empty());
    const auto [it, fresh] = names.emplace(spec.name, e.path());
    EXPECT_TRUE(fresh) << "sweep name '" << spec.name << "' is also used by " << it->second;
    std::set<std::string> ids, labels;
    for (const auto& j : jobs) ids.insert(j.experiment.run_id), labels.insert(j.label);
    EXPECT_EQ(ids.size(), jobs.size()) << "two rows of the spec are the same experiment";
    const std::string baseline = spec.report.value("baseline", "");
    if (!baseline.empty()) {
      EXPECT_TRUE(labels.count(baseline)) << "report.baseline '" << baseline << "' is no row";
    }
  }
  EXPECT_GE(specs, 15);
  int experiments = 0;
  for (const char* profile : {"tiny", "cpu", "paper"})
    for (const auto& e : fs::directory_iterator(root / "experiments" / profile)) {
      if (e.path().extension() != ".yaml") continue;
      ++experiments;
      SCOPED_TRACE(e.path().string());
      EXPECT_NO_THROW(config::resolve_experiment(e.path(), {}));
    }
  EXPECT_GE(experiments, 15);
}

// Table 6 as a factorial grid: 24 cells (reweighting only with the past term), and the paper's rows (a)-(h)
// are cells of it with the run ids of their preset spelling in sweeps/cpu/table6.yaml.
TEST(SweepSpec, Table6FactorialHoldsThePaperRowsUnderTheirRunIds) {
  const fs::path root(MOTIONLAB_SOURCE_DIR);
  const auto grid = sweep::expand(sweep::read_sweep(root / "sweeps/cpu/table6_factorial.yaml"));
  const auto rows = sweep::expand(sweep::read_sweep(root / "sweeps/cpu/table6.yaml"));
  std::set<std::string> cells, grid_ids;
  for (const auto& j : grid) {
    cells.insert(j.label);
    grid_ids.insert(j.experiment.run_id);
    EXPECT_FALSE(!j.experiment.config.loss.shape.past_term && j.experiment.config.loss.shape.reweight) << j.label;
  }
  EXPECT_EQ(cells.size(), 24u);
  EXPECT_EQ(grid.size(), 24u * 3u);
  int found = 0;
  for (const auto& r : rows) {
    if (r.label.rfind("(i)", 0) == 0) continue;  // (i) adds the seg head: not a cell of the loss grid
    EXPECT_TRUE(grid_ids.count(r.experiment.run_id)) << r.label << " seed " << r.seed << " is no cell of the grid";
    ++found;
  }
  EXPECT_EQ(found, 8 * 3);
  // Eight of the 24 cells are the paper's rows (a)-(h), named by their preset; the other 16 are loss variants
  // that no preset names, hashed by their options.
  int presets = 0;
  for (const auto& j : grid)
    if (j.seed == 0 && j.experiment.canonical["loss"].contains("preset")) ++presets;
  EXPECT_EQ(presets, 8);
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
    {
      // A runner claims only its own jobs: rows added by another runner's newer spec are not among them.
      store::Store c(db);
      c.add_sweep_run("s", "run3", "g", 3, "row", 1, nlohmann::json::object());
      c.add_sweep_run("s", "run4", "g", 4, "row", 1, nlohmann::json::object());
      const std::vector<std::string> mine = {"run0", "run1", "run4"};
      const auto x = c.claim("s", "w8", store::now_seconds(), 60, false, 2, &mine);
      ASSERT_TRUE(x);
      EXPECT_EQ(*x, "run4");
      EXPECT_FALSE(c.claim("s", "w8", store::now_seconds(), 60, false, 2, &mine));
      const std::vector<std::string> none;
      EXPECT_FALSE(c.claim("s", "w8", store::now_seconds(), 60, false, 2, &none));
      const auto y = c.claim("s", "w8", store::now_seconds(), 60, false, 2);
      ASSERT_TRUE(y);
      EXPECT_EQ(*y, "run3");
    }
    // A lease without heartbeat for longer than stale_s is taken over.
    EXPECT_TRUE(b.claim("s", "w9", store::now_seconds() + 120, 60, false, 2));
    d.write("run/metrics.json", R"({"split": "test", "static": {"count": 5, "mean": 0.1, "median": 0.0},
      "slow": {"count": 2, "mean": 0.5, "median": 0.4}, "fast": {"count": 1, "mean": 2.0, "median": 2.0},
      "static_sources": {"bg": {"count": 4, "moved_fraction": 0.25, "mean": 0.1, "share_of_static_mean": 0.08},
                         "fg": {"count": 1, "moved_fraction": 1.0, "mean": 0.1, "share_of_static_mean": 0.02},
                         "bg_near_moving": {"count": 2, "moved_fraction": 0.5, "mean": 0.2, "share_of_static_mean": 0.06}},
      "val": {"static": {"count": 1, "mean": 0.2, "median": 0.2}}})");
    d.write("run/status.json", R"({"state": "done"})");
    d.write("run/train.jsonl", "{\"stage\": \"motion\", \"epoch\": 1, \"loss\": 0.5, \"terms\": {\"static\": 0.1}}\n");
    a.import_run("run0", d / "run");
    a.import_run("run0", d / "run");
    sqlite3_stmt* s = nullptr;
    sqlite3_prepare_v2(a.handle(), "SELECT COUNT(*) FROM metrics WHERE run_id = 'run0'", -1, &s, nullptr);
    sqlite3_step(s);
    EXPECT_EQ(sqlite3_column_int(s, 0), 9 + 6 + 3);  // 9 protocol values, 3 static sources x 2, 3 val
    sqlite3_finalize(s);
    sqlite3_prepare_v2(a.handle(), "SELECT value FROM metrics WHERE run_id = 'run0' AND split = 'test' AND name = 'static_bg_near_moving'", -1, &s, nullptr);
    ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
    EXPECT_DOUBLE_EQ(sqlite3_column_double(s, 0), 0.06);
    sqlite3_finalize(s);
    sqlite3_prepare_v2(a.handle(), "SELECT value FROM metrics WHERE run_id = 'run0' AND split = 'test' AND name = 'static_fg'", -1, &s, nullptr);
    ASSERT_EQ(sqlite3_step(s), SQLITE_ROW);
    EXPECT_DOUBLE_EQ(sqlite3_column_double(s, 0), 0.02);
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
  // The sweep's own report names the claims it shows; the report over every sweep writes the scoreboard.
  const auto files = report::write_reports(db, "", {"md"}, d / "out");
  ASSERT_TRUE(fs::exists(d / "out" / "paper.md"));
  EXPECT_EQ(read_file(d / "out" / "paper.md"), board);
  const std::string own = read_file(d / "out" / "fixed.md");
  EXPECT_NE(own.find("Sweep `fixed`: 5 claims: 2 reproduced, 0 reversed, 0 equivalent, 2 undecided (0 of them mixed runs), 1 pending."),
            std::string::npos) << own;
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

TEST(Store, AVersion1DatabaseIsMigratedKeepingItsRuns) {
  test::TempDir d;
  const fs::path db = d / "old.sqlite";
  store::create_database_at_schema(db, 1);
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  ASSERT_EQ(sqlite3_exec(h, "INSERT INTO sweeps VALUES ('s', '{\"name\": \"s\"}', 0);"
                            "INSERT INTO runs(run_id, group_id, config_json, created) VALUES ('run0', 'g', '{}', 0);"
                            "INSERT INTO sweep_runs VALUES ('s', 'run0', 0, 'row', 0);", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(h);
  store::Store s(db);
  EXPECT_TRUE(s.run("run0"));
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(s.handle(), "PRAGMA user_version", -1, &st, nullptr);
  sqlite3_step(st);
  EXPECT_EQ(sqlite3_column_int(st, 0), store::kSchemaVersion);
  sqlite3_finalize(st);
  EXPECT_EQ(sqlite3_exec(s.handle(), "SELECT COUNT(*) FROM figures", nullptr, nullptr, nullptr), SQLITE_OK);
  EXPECT_EQ(sqlite3_exec(s.handle(), "SELECT COUNT(*) FROM submissions", nullptr, nullptr, nullptr), SQLITE_OK);
  EXPECT_EQ(s.run("run0")->version, "");  // never finished: no result, no version
}

// Schema 4 keeps results per code version: a store of schema 3 with finished runs opens with every run and
// metric still there, each under the version its provenance names.
TEST(Store, ASchema3StoreKeepsEveryRunAndMetricUnderItsVersion) {
  test::TempDir d;
  const fs::path db = d / "v3.sqlite";
  store::create_database_at_schema(db, 3);
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  ASSERT_EQ(sqlite3_exec(h, R"(
INSERT INTO sweeps VALUES ('s', '{"name": "s", "report": {"columns": ["static.mean"]}}', 0);
INSERT INTO runs(run_id, group_id, config_json, state, created, finished, git_sha, git_dirty, libtorch, dataset_hash)
  VALUES ('clean', 'g', '{"train": {"precision": "bf16"}}', 'done', 0, 1, '0123456789abcdef0123', 0, '1.13.1', 'h'),
         ('dirty', 'g', '{}', 'done', 0, 2, 'fedcba9876543210fedc', 1, '1.13.1', 'h'),
         ('nosha', 'g', '{}', 'done', 0, 3, '', 0, '', 'h'),
         ('todo', 'g', '{}', 'pending', 0, NULL, NULL, NULL, NULL, NULL);
INSERT INTO sweep_runs VALUES ('s', 'clean', 0, 'row', 0), ('s', 'dirty', 0, 'row', 1), ('s', 'nosha', 0, 'row', 2),
  ('s', 'todo', 0, 'row', 3);
INSERT INTO metrics VALUES ('clean', 'test', 'static.mean', 0.25), ('dirty', 'test', 'static.mean', 0.5),
  ('nosha', 'test', 'static.mean', 0.75), ('clean', 'val', 'static.mean', 0.1);
)", nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(h);
  store::Store s(db);
  EXPECT_EQ(s.run("clean")->version, "0123456789ab");
  EXPECT_EQ(s.run("dirty")->version, "fedcba987654+dirty");
  EXPECT_EQ(s.run("nosha")->version, "unrecorded");
  EXPECT_EQ(s.run("todo")->version, "");
  auto count = [&](const std::string& sql) {
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(s.handle(), sql.c_str(), -1, &st, nullptr);
    int v = -1;
    if (sqlite3_step(st) == SQLITE_ROW) v = sqlite3_column_int(st, 0);
    sqlite3_finalize(st);
    return v;
  };
  EXPECT_EQ(count("SELECT COUNT(*) FROM metrics"), 4);
  EXPECT_EQ(count("SELECT COUNT(*) FROM metrics m JOIN runs r ON r.run_id = m.run_id AND r.version = m.version"), 4);
  EXPECT_EQ(count("SELECT COUNT(*) FROM results"), 3);
  EXPECT_EQ(count("SELECT COUNT(*) FROM results WHERE run_id = 'clean' AND precision = 'bf16' AND libtorch = '1.13.1'"), 1);
  const auto stats = s.group_stats("test");
  ASSERT_EQ(stats.size(), 1u);
  EXPECT_EQ(stats[0].n, 3);
  EXPECT_NEAR(stats[0].mean, 0.5, 1e-12);
  const auto versions = s.versions("s");
  ASSERT_EQ(versions.size(), 3u);
  EXPECT_EQ(versions.front().version, "0123456789ab");  // oldest result first
  const auto t = report::build_table(db, "s");
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.rows[0].cells[0].n, 3);
  EXPECT_EQ(report::build_table(db, "s", "fedcba987654+dirty").rows[0].cells[0].n, 1);
}

// A second result of a run id under a new code version is kept beside the first; reports show the newest
// by default and either on request, and --compare flags a change beyond the seed noise.
TEST(Store, ResultsOfTwoCodeVersionsAreBothKeptAndCompared) {
  test::TempDir d;
  const fs::path db = d / "r.sqlite";
  {
    store::Store s(db);
    s.upsert_sweep("s", nlohmann::json{{"name", "s"}, {"title", "T"}, {"report", {{"columns", {"static.mean", "bg_acc"}}}}});
    for (int i = 0; i < 3; ++i) s.add_sweep_run("s", "run" + std::to_string(i), "g", 0, "row", i, nlohmann::json::object());
    auto finish = [&](int i, const std::string& version, double stat, double acc) {
      const fs::path dir = d / (version + std::to_string(i));
      fs::create_directories(dir);
      write_file_atomic(dir / "metrics.json", nlohmann::json{{"split", "test"}, {"static", {{"count", 5}, {"mean", stat}, {"median", stat}}},
                                                             {"bg_acc", acc}, {"fg_acc", 0.5}, {"overall_acc", 0.5}}.dump());
      write_file_atomic(dir / "status.json", nlohmann::json{{"state", "done"}, {"provenance", {{"code_version", version}}}}.dump());
      s.import_run("run" + std::to_string(i), dir);
    };
    for (int i = 0; i < 3; ++i) finish(i, "A", 0.10 + 0.01 * i, 0.90 + 0.01 * i);
    for (int i = 0; i < 3; ++i) finish(i, "B", 0.10 + 0.01 * i, 0.90 + 0.01 * i);  // no change
    for (int i = 0; i < 3; ++i) finish(i, "C", 0.30 + 0.01 * i, 0.99 + 0.001 * i);  // static worse, bg_acc better
    EXPECT_EQ(s.run("run1")->version, "C");
    EXPECT_EQ(s.versions("s").size(), 3u);
  }
  EXPECT_NEAR(report::build_table(db, "s").rows[0].cells[0].mean, 0.31, 1e-12);
  EXPECT_NEAR(report::build_table(db, "s", "A").rows[0].cells[0].mean, 0.11, 1e-12);
  const auto same = report::compare_versions(db, "s", "A..B");
  EXPECT_EQ(same.worse + same.better, 0);
  const auto moved = report::compare_versions(db, "s", "B..C");
  EXPECT_EQ(moved.worse, 1);
  EXPECT_EQ(moved.better, 1);
  EXPECT_EQ(moved.rows[0].cells[0].flag, 1);
  EXPECT_EQ(moved.rows[0].cells[1].flag, -1);
  const std::string md = report::render_comparison(moved);
  EXPECT_NE(md.find("**worse**"), std::string::npos) << md;
  EXPECT_NE(md.find("*better*"), std::string::npos) << md;
  EXPECT_NE(test::input_error_of([&] { report::compare_versions(db, "s", "A..Z"); }).find("recorded: A, B, C"), std::string::npos);
  EXPECT_NE(test::input_error_of([&] { report::compare_versions(db, "s", "AB"); }).find("expected OLD..NEW"), std::string::npos);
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
