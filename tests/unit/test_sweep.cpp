// Sweep specs: expansion, rejections with file, line and key, and the committed specs and experiments.
#include <gtest/gtest.h>

#include <sqlite3.h>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <map>
#include <set>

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
       "report.claims[0].kind: expected paper, diagnostic, demo or old-data"},
      {"axes:\n  - variants: [{label: a}, {label: b}]\nreport:\n  claim_kind: table\n  claims:\n    - {claim: x, from: a, to: b, metric: slow.mean, expect: lower}\n",
       "report.claim_kind: expected paper, diagnostic, demo or old-data"},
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

