// `motionlab sweep plan|run|status` and `report` as a user runs them on a tiny sweep: done runs are skipped,
// two concurrent runners never execute a run twice, and a runner killed (SIGKILL) at random moments and
// restarted ends with every run done exactly once and loadable checkpoints.
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <thread>

#include <nlohmann/json.hpp>

#include "core/fs.hpp"
#include "core/strings.hpp"
#include "store/store.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::test;
namespace fs = std::filesystem;

namespace {

void write_spec(const TempDir& d) {
  d.write("tiny.yaml", "name: tiny\nbase: " + (fs::path(MOTIONLAB_SOURCE_DIR) / "experiments/tiny/selfmotion_ng.yaml").string() +
                           "\noverrides:\n  data.dataset: " + synth_fixture().string() + "\n  runtime.cache_dir: " +
                           (d / "cache").string() + "\n  runtime.runs_dir: " + (d / "runs").string() + R"(
axes:
  - variants:
      - {label: "(a) Chamfer-L2", set: {loss.preset: chamfer_l2}, reference: {static: 0.524, slow: 0.824, fast: 2.274}}
      - {label: "(d) Chamfer-GM", set: {loss.preset: chamfer_gm}}
      - {label: "(h) RCCD + smooth", set: {loss.preset: rccd_smooth}}
report: {baseline: "(a) Chamfer-L2"}
)");
  const auto p = run_motionlab({"data", "prepare", "--profile", "tiny", "--dataset", synth_fixture().string(),
                                "runtime.cache_dir=" + (d / "cache").string()});
  ASSERT_EQ(p.exit_code, 0) << p.err;
}

int query_int(const fs::path& db, const std::string& sql) {
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h, sql.c_str(), -1, &s, nullptr);
  int v = -1;
  if (sqlite3_step(s) == SQLITE_ROW) v = sqlite3_column_int(s, 0);
  sqlite3_finalize(s);
  sqlite3_close(h);
  return v;
}

std::vector<std::string> sweep_args(const TempDir& d, const std::string& cmd, std::vector<std::string> extra = {}) {
  std::vector<std::string> a{"sweep", cmd, (d / "tiny.yaml").string(), "--db", (d / "r.sqlite").string()};
  a.insert(a.end(), extra.begin(), extra.end());
  return a;
}

// Epoch lines of each run's log: a run executed twice would log its epochs twice.
void expect_each_run_trained_once(const TempDir& d) {
  int runs = 0;
  for (const auto& e : fs::directory_iterator(d / "runs")) {
    ++runs;
    const std::string log = read_file(e.path() / "train.jsonl");
    EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 2) << e.path();
    const auto ev = run_motionlab({"eval", e.path().string(), "--threads", "1"});
    EXPECT_EQ(ev.exit_code, 0) << ev.err;  // the checkpoint loads
  }
  EXPECT_EQ(runs, 3);
  EXPECT_EQ(query_int(d / "r.sqlite", "SELECT COUNT(*) FROM runs WHERE state = 'done'"), 3);
  EXPECT_EQ(query_int(d / "r.sqlite", "SELECT COUNT(*) FROM metrics WHERE split = 'test' AND name = 'static.mean'"), 3);
}

}  // namespace

TEST(CliSweep, PlanRunSkipAndReport) {
  TempDir d;
  write_spec(d);
  auto p = run_motionlab(sweep_args(d, "plan"));
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_NE(p.out.find("tiny: 3 jobs"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("0 of 3 done"), std::string::npos);
  EXPECT_FALSE(fs::exists(d / "runs"));  // planning does no work
  auto r = run_motionlab(sweep_args(d, "run", {"--jobs", "2"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("3 of 3 runs done (3 ran now"), std::string::npos) << r.out;
  r = run_motionlab(sweep_args(d, "run", {"--jobs", "2"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("(0 ran now, 3 already done)"), std::string::npos) << r.out;
  const auto st = run_motionlab(sweep_args(d, "status"));
  EXPECT_NE(st.out.find("3 done"), std::string::npos) << st.out;
  const auto rep = run_motionlab({"report", "--sweep", "tiny", "--db", (d / "r.sqlite").string(), "--out", (d / "report").string()});
  ASSERT_EQ(rep.exit_code, 0) << rep.err;
  const std::string md = read_file(d / "report/tiny.md");
  EXPECT_NE(md.find("| (a) Chamfer-L2 | 1/1 |"), std::string::npos) << md;
  EXPECT_NE(md.find("0.5240"), std::string::npos);  // the paper's number beside ours
  EXPECT_TRUE(fs::exists(d / "report/tiny.html"));
  EXPECT_TRUE(fs::exists(d / "report/tiny.tex"));
  // The same runs as one table (docs/results.md): a header, one line per run and split, the row labels and
  // the metrics as columns.
  const auto csv = run_motionlab({"results", "export", "--db", (d / "r.sqlite").string(), "--sweep", "tiny", "--split", "test"});
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  const auto lines = [](const std::string& text) {
    std::size_t n = 0;
    for (const auto& l : split(text, '\n')) n += !l.empty();
    return n;
  };
  EXPECT_EQ(lines(csv.out), 4u) << csv.out;
  EXPECT_EQ(csv.out.rfind("sweep,row,label,seed,run_id,state,version,split,", 0), 0u) << csv.out;
  EXPECT_NE(csv.out.find(",slow.mean,"), std::string::npos) << csv.out;
  EXPECT_NE(csv.out.find("\ntiny,0,(a) Chamfer-L2,"), std::string::npos) << csv.out;
  const auto jl = run_motionlab({"results", "export", "--db", (d / "r.sqlite").string(), "--format", "jsonl", "--out", (d / "r.jsonl").string()});
  ASSERT_EQ(jl.exit_code, 0) << jl.err;
  EXPECT_EQ(lines(read_file(d / "r.jsonl")), 3u * 2u);  // 3 runs x (val, test)
  // A finished run re-scored in its folder (as `eval RUN_DIR` does) reaches the store on `collect`; with
  // no SLURM submission, collect does not ask squeue.
  const fs::path one = fs::directory_iterator(d / "runs")->path();
  auto m = nlohmann::json::parse(read_file(one / "metrics.json"));
  const auto scored = m;
  m["static"]["mean"] = 7.25;
  write_file_atomic(one / "metrics.json", m.dump());
  d.write("squeue-marker", "#!/bin/sh\ntouch " + (d / "squeue-was-called").string() + "\nexit 0\n");
  fs::permissions(d / "squeue-marker", fs::perms::owner_all);
  const auto col = run_motionlab(sweep_args(d, "collect", {"--squeue", (d / "squeue-marker").string()}));
  ASSERT_EQ(col.exit_code, 0) << col.err;
  EXPECT_NE(col.out.find("3 of 3 done"), std::string::npos) << col.out;
  EXPECT_FALSE(fs::exists(d / "squeue-was-called"));
  EXPECT_EQ(query_int(d / "r.sqlite", "SELECT COUNT(*) FROM metrics WHERE split = 'test' AND name = 'static.mean' AND value = 7.25"), 1);
  // `collect --reevaluate` scores every finished run again (test and val) before importing: a metrics.json
  // from an older evaluator (here: a tampered value, a stale val split, no diagnostics) is replaced by the
  // evaluator's, and what training recorded beside it (timings) stays.
  m["val"]["slow"]["mean"] = 9.5;
  m.erase("diagnostics");
  write_file_atomic(one / "metrics.json", m.dump());
  const auto re = run_motionlab(sweep_args(d, "collect", {"--reevaluate", "--threads-per-job", "1"}));
  ASSERT_EQ(re.exit_code, 0) << re.err;
  EXPECT_NE(re.out.find("re-evaluated 3/3"), std::string::npos) << re.out;
  EXPECT_NE(re.out.find("3 re-evaluated"), std::string::npos) << re.out;
  const auto fresh = nlohmann::json::parse(read_file(one / "metrics.json"));
  EXPECT_EQ(fresh["static"], scored["static"]);
  EXPECT_EQ(fresh["val"]["slow"], scored["val"]["slow"]);
  EXPECT_EQ(fresh["diagnostics"], scored["diagnostics"]);
  EXPECT_EQ(fresh["training"], scored["training"]);
  EXPECT_EQ(query_int(d / "r.sqlite", "SELECT COUNT(*) FROM metrics WHERE value = 7.25 OR value = 9.5"), 0);
  EXPECT_EQ(query_int(d / "r.sqlite", "SELECT COUNT(*) FROM metrics WHERE split = 'test' AND name = 'no_zeroing.static'"), 3);
  expect_each_run_trained_once(d);
  // Archived runs of a world this machine lacks (their data hash is not the dataset's here): a plain collect
  // into a new store imports none; `collect --archived` (scripts/results.sh restore) imports every one.
  for (const auto& e : fs::directory_iterator(d / "runs")) {
    auto status = nlohmann::json::parse(read_file(e.path() / "status.json"));
    status["data_hash"] = "a-world-not-here";
    write_file_atomic(e.path() / "status.json", status.dump());
  }
  const std::string other = (d / "other.sqlite").string();
  auto plain = run_motionlab({"sweep", "collect", (d / "tiny.yaml").string(), "--db", other});
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  EXPECT_NE(plain.out.find("0 of 3 done"), std::string::npos) << plain.out;
  auto archived = run_motionlab({"sweep", "collect", (d / "tiny.yaml").string(), "--db", (d / "archived.sqlite").string(), "--archived"});
  ASSERT_EQ(archived.exit_code, 0) << archived.err;
  EXPECT_NE(archived.out.find("3 of 3 done"), std::string::npos) << archived.out;
}

// A factorial grid over two loss options runs end to end and its report has the main effects and the
// interaction of the two axes.
TEST(CliSweep, AFactorialGridRunsAndItsReportHasTheMainEffects) {
  TempDir d;
  write_spec(d);
  d.write("grid.yaml", "name: grid\nbase: " + (fs::path(MOTIONLAB_SOURCE_DIR) / "experiments/tiny/selfmotion_ng.yaml").string() +
                           "\noverrides:\n  data.dataset: " + synth_fixture().string() + "\n  runtime.cache_dir: " +
                           (d / "cache").string() + "\n  runtime.runs_dir: " + (d / "runs").string() + R"(
  train.epochs: 1
axes:
  - grid:
      loss.past_term: [false, true]
      loss.smooth_weight: [0.0, 1.0]
)");
  const std::string db = (d / "r.sqlite").string();
  const auto plan = run_motionlab({"sweep", "plan", (d / "grid.yaml").string(), "--db", db});
  ASSERT_EQ(plan.exit_code, 0) << plan.err;
  EXPECT_NE(plan.out.find("4 jobs"), std::string::npos) << plan.out;
  const auto r = run_motionlab({"--threads", "2", "sweep", "run", (d / "grid.yaml").string(), "--db", db});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rep = run_motionlab({"report", "--sweep", "grid", "--db", db, "--out", (d / "rep").string(), "--no-figures",
                                  "--format", "md,tex,html"});
  ASSERT_EQ(rep.exit_code, 0) << rep.err;
  const std::string md = read_file(d / "rep/grid.md");
  EXPECT_NE(md.find("## Main effects"), std::string::npos) << md;
  EXPECT_NE(md.find("| loss.past_term | false \u2192 true | 2 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| loss.smooth_weight | 0.0 \u2192 1.0 | 2 |"), std::string::npos) << md;
  EXPECT_NE(md.find("| loss.past_term \u00d7 loss.smooth_weight |"), std::string::npos) << md;
  EXPECT_NE(read_file(d / "rep/grid.html").find("<h2>Main effects</h2>"), std::string::npos);
}

// Two runners write the store while `report` and `sweep status` read it: no reader or writer ever sees a
// locked database (WAL, busy timeout), and every report renders.
TEST(CliSweep, TwoConcurrentRunnersExecuteEachRunOnce) {
  TempDir d;
  write_spec(d);
  const int a = spawn_motionlab(sweep_args(d, "run", {"--threads-per-job", "1"}), d / "a.log");
  const int b = spawn_motionlab(sweep_args(d, "run", {"--threads-per-job", "1", "--join"}), d / "b.log");
  int status_a = -1, status_b = -1, reads = 0;
  while (status_a < 0 || status_b < 0) {
    int st = 0;
    if (status_a < 0 && ::waitpid(a, &st, WNOHANG) == a) status_a = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
    if (status_b < 0 && ::waitpid(b, &st, WNOHANG) == b) status_b = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
    if (!fs::exists(d / "r.sqlite")) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    const auto rep = run_motionlab({"report", "--sweep", "tiny", "--db", (d / "r.sqlite").string(), "--out",
                                    (d / "rep").string(), "--no-figures"});
    const auto stat = run_motionlab(sweep_args(d, "status"));
    ++reads;
    // Before the runners registered the sweep a report may name it unknown; never a lock or a torn read.
    if (rep.exit_code != 0) {
      EXPECT_NE(rep.err.find("no sweep named"), std::string::npos) << rep.err;
    }
    EXPECT_EQ(stat.exit_code, 0) << stat.err;
    for (const auto* r : {&rep, &stat}) EXPECT_EQ(r->err.find("locked"), std::string::npos) << r->err;
  }
  EXPECT_EQ(status_a, 0) << read_file(d / "a.log");
  EXPECT_EQ(status_b, 0) << read_file(d / "b.log");
  EXPECT_GE(reads, 3);
  std::printf("%d report + status reads while the two runners wrote\n", reads);
  expect_each_run_trained_once(d);
  EXPECT_EQ(query_int(d / "r.sqlite", "SELECT MAX(attempts) FROM runs"), 1);
}

// A sweep over a data key builds the sample cache of each data config before training; a data config whose
// cache cannot be built fails its runs with the prepare log named.
TEST(CliSweep, ASweepPreparesTheCachesItsRunsNeed) {
  TempDir d;
  auto spec = [&](const std::string& name, const std::string& dataset) {
    d.write(name + ".yaml", "name: " + name + "\nbase: " +
                                (fs::path(MOTIONLAB_SOURCE_DIR) / "experiments/tiny/selfmotion_ng.yaml").string() +
                                "\noverrides:\n  data.dataset: " + dataset + "\n  runtime.cache_dir: " +
                                (d / "cache").string() + "\n  runtime.runs_dir: " + (d / "runs").string() + R"(
  train.epochs: 1
axes:
  - grid:
      data.ground.method: [ransac, zones]
)");
  };
  spec("ground", synth_fixture().string());
  const std::string db = (d / "r.sqlite").string();
  const auto r = run_motionlab({"--threads", "2", "sweep", "run", (d / "ground.yaml").string(), "--db", db});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("2 of 2 runs done"), std::string::npos) << r.out;
  int caches = 0;
  for (const auto& e : fs::directory_iterator(d / "cache")) caches += fs::exists(e.path() / "manifest.json");
  EXPECT_EQ(caches, 2);
  int logs = 0;
  for (const auto& e : fs::directory_iterator(d / "runs")) logs += fs::exists(e.path() / "prepare.log");
  EXPECT_EQ(logs, 2);

  // No dataset there: prepare fails, the runs fail naming the log, nothing trains.
  spec("broken", (d / "no-such-dataset").string());
  const auto b = run_motionlab({"--threads", "2", "sweep", "run", (d / "broken.yaml").string(), "--db", db});
  EXPECT_EQ(b.exit_code, 1) << b.out << b.err;
  EXPECT_NE(b.out.find("0 of 2 runs done"), std::string::npos) << b.out;
  EXPECT_EQ(query_int(d / "r.sqlite", "SELECT COUNT(*) FROM runs WHERE state = 'failed' AND reason LIKE 'data prepare failed (log: %prepare.log)'"), 2);
}

// Scheduled sweeps across code versions: a sweep done at version A is skipped at version B unless
// --rerun-on-new-code, which retrains it and keeps both results; --compare shows both, flags nothing when
// nothing changed, and a planted regression in C is flagged and fails --fail-on-regression. The code
// versions are $MOTIONLAB_CODE_VERSION (the test's stand-in for commits); C's regression is planted in its
// results (tiny two-epoch trainings are dominated by their seeds: a loss-weight change moves nothing
// beyond the seed noise, measured in the closing note of issue 26).
TEST(CliSweep, ResultsAreKeptPerCodeVersionAndComparedAcrossThem) {
  TempDir d;
  write_spec(d);
  d.write("seeds.yaml", "name: seeds\nbase: " + (fs::path(MOTIONLAB_SOURCE_DIR) / "experiments/tiny/selfmotion_ng.yaml").string() +
                            "\noverrides:\n  data.dataset: " + synth_fixture().string() + "\n  runtime.cache_dir: " +
                            (d / "cache").string() + "\n  runtime.runs_dir: " + (d / "runs").string() + R"(
  train.epochs: 1
axes:
  - variants:
      - {label: "(h) RCCD + smooth", set: {loss.preset: rccd_smooth}}
seeds: [0, 1, 2]
)");
  const std::string db = (d / "r.sqlite").string(), spec = (d / "seeds.yaml").string();
  auto at = [&](const std::string& version, const std::vector<std::string>& args) {
    ::setenv("MOTIONLAB_CODE_VERSION", version.c_str(), 1);
    auto r = run_motionlab(args);
    ::unsetenv("MOTIONLAB_CODE_VERSION");
    return r;
  };
  const std::vector<std::string> run{"--threads", "2", "sweep", "run", spec, "--db", db};
  auto r = at("vA", run);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("3 of 3 runs done (3 ran now"), std::string::npos) << r.out;
  r = at("vB", run);
  EXPECT_NE(r.out.find("(0 ran now, 3 already done)"), std::string::npos) << r.out;
  auto rerun = run;
  rerun.push_back("--rerun-on-new-code");
  r = at("vB", rerun);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("3 of 3 runs done (3 ran now"), std::string::npos) << r.out;
  EXPECT_EQ(query_int(d / "r.sqlite", "SELECT COUNT(DISTINCT version) FROM results"), 2);
  EXPECT_EQ(query_int(d / "r.sqlite", "SELECT COUNT(*) FROM metrics WHERE split = 'test' AND name = 'static.mean'"), 6);
  int kept = 0;
  for (const auto& e : fs::directory_iterator(d / "runs")) kept += e.path().filename().string().find(".code-vA") != std::string::npos;
  EXPECT_EQ(kept, 3) << "the folders of version vA are kept beside the new ones";

  const std::vector<std::string> cmp{"report", "--sweep", "seeds", "--db", db, "--compare", "vA..vB", "--fail-on-regression"};
  auto c = run_motionlab(cmp);
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
  EXPECT_NE(c.out.find("vA -> vB"), std::string::npos) << c.out;
  EXPECT_NE(c.out.find("0 change(s) worse and 0 better"), std::string::npos) << c.out;

  // Version vC: every run's static error 0.5 m worse (its results planted, imported as vC).
  {
    store::Store s(d / "r.sqlite");
    for (const auto& row : s.sweep_runs("seeds")) {
      const fs::path dir = d / "runs" / row.run_id;
      auto m = nlohmann::json::parse(read_file(dir / "metrics.json"));
      m["static"]["mean"] = m["static"]["mean"].get<double>() + 0.5;
      write_file_atomic(dir / "metrics.json", m.dump());
      auto st = nlohmann::json::parse(read_file(dir / "status.json"));
      st["provenance"]["code_version"] = "vC";
      write_file_atomic(dir / "status.json", st.dump());
      s.import_run(row.run_id, dir);
    }
  }
  c = run_motionlab({"report", "--sweep", "seeds", "--db", db, "--compare", "vB..vC", "--fail-on-regression"});
  EXPECT_EQ(c.exit_code, 1) << c.out << c.err;
  EXPECT_NE(c.out.find("**worse**"), std::string::npos) << c.out;
  EXPECT_EQ(c.err_lines().size(), 1u) << c.err;
  EXPECT_NE(c.err.find("seeds: 1 change(s) from vB to vC worse beyond the seed noise"), std::string::npos) << c.err;
  c = run_motionlab({"report", "--sweep", "seeds", "--db", db, "--compare", "vB..vZ"});
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_NE(c.err.find("no results of version 'vZ' (recorded: vA, vB, vC)"), std::string::npos) << c.err;
}

// Two sweeps share run ids. B trains them again at a new code version (--rerun-on-new-code): A's rows stay at
// the version A read (its pins), B's move. A's seeds added by an --until-decided plan and both sweeps' versions
// come back in a new store from the run folders (the moved-aside <id>.code-<version> ones included) and the
// first store's manifest, and the reports of both stores are the same bytes. Without the manifest a sweep
// reads its runs' newest results; --code-version picks another.
TEST(CliSweep, ASweepKeepsTheVersionItReadWhenAnotherRetrainsItsRunsAndAManifestRestoresBoth) {
  TempDir d;
  write_spec(d);
  auto spec_text = [&](const std::string& name) {
    return "name: " + name + "\nbase: " + (fs::path(MOTIONLAB_SOURCE_DIR) / "experiments/tiny/selfmotion_ng.yaml").string() +
           "\noverrides:\n  data.dataset: " + synth_fixture().string() + "\n  runtime.cache_dir: " + (d / "cache").string() +
           "\n  runtime.runs_dir: " + (d / "runs").string() + R"(
  train.epochs: 1
axes:
  - variants:
      - {label: "(h) RCCD + smooth", set: {loss.preset: rccd_smooth}}
seeds: [0, 1]
)";
  };
  d.write("a.yaml", spec_text("shared_a"));
  d.write("b.yaml", spec_text("shared_b"));
  const std::string db = (d / "r.sqlite").string(), a = (d / "a.yaml").string(), b = (d / "b.yaml").string();
  auto at = [&](const std::string& version, std::vector<std::string> args) {
    ::setenv("MOTIONLAB_CODE_VERSION", version.c_str(), 1);
    args.insert(args.begin(), {"--threads", "2"});
    auto r = run_motionlab(args);
    ::unsetenv("MOTIONLAB_CODE_VERSION");
    return r;
  };
  auto r = at("vA", {"sweep", "run", a, "--db", db});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  // A plan of looks that added seed 2 to A's row (what `sweep run --until-decided` stores).
  {
    store::Store s(db);
    auto stored = s.sweep_spec("shared_a");
    stored["sequential"] = {{"stages", {2, 3}}, {"extra_seeds", {{"(h) RCCD + smooth", {2}}}}};
    s.set_sweep_spec("shared_a", stored);
  }
  r = at("vA", {"sweep", "run", a, "--db", db});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("3 of 3 runs done (1 ran now, 2 already done)"), std::string::npos) << r.out;
  r = at("vA", {"sweep", "run", b, "--db", db});
  EXPECT_NE(r.out.find("2 of 2 runs done (0 ran now, 2 already done)"), std::string::npos) << r.out;
  // The run ids of a sweep's rows, by row and seed.
  auto versions_ids = [&](const std::string& store, const std::string& sweep) {
    std::vector<std::string> out;
    store::Store s(store);
    for (const auto& row : s.sweep_runs(sweep)) out.push_back(row.run_id);
    return out;
  };
  // The report of every sweep, its figures' gnuplot scripts included (the BEV field and training curves
  // of each row's first seed, at the version the sweep reads).
  auto report = [&](const std::string& store, const std::string& out) {
    const auto rep = run_motionlab({"report", "--db", store, "--out", (d / out).string()});
    EXPECT_EQ(rep.exit_code, 0) << rep.err;
    EXPECT_TRUE(fs::exists(d / out / "figures/shared_a/bev_row1.gp")) << rep.out;
  };
  auto figures_of = [&](const std::string& out) {
    return read_file(d / out / "figures/shared_a/bev_row1.gp") + read_file(d / out / "figures/shared_a/curves.gp");
  };
  report(db, "rep0");
  r = at("vB", {"sweep", "run", b, "--db", db, "--rerun-on-new-code"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("2 of 2 runs done (2 ran now"), std::string::npos) << r.out;

  // The version of each row a sweep's table reads (results export: one row per run and split).
  auto versions = [&](const std::string& store, const std::string& sweep) {
    const auto e = run_motionlab({"results", "export", "--db", store, "--sweep", sweep, "--split", "test", "--format", "jsonl"});
    EXPECT_EQ(e.exit_code, 0) << e.err;
    std::vector<std::string> out;
    for (const auto& line : split(e.out, '\n'))
      if (!line.empty()) out.push_back(nlohmann::json::parse(line)["version"].get<std::string>());
    return out;
  };
  EXPECT_EQ(versions(db, "shared_a"), (std::vector<std::string>{"vA", "vA", "vA"})) << "B's rerun moved A's rows";
  EXPECT_EQ(versions(db, "shared_b"), (std::vector<std::string>{"vB", "vB"}));
  report(db, "rep1");
  const std::string md_a = read_file(d / "rep1/shared_a.md"), md_b = read_file(d / "rep1/shared_b.md");
  EXPECT_EQ(md_a, read_file(d / "rep0/shared_a.md")) << "B's rerun changed A's report";
  EXPECT_EQ(figures_of("rep1"), figures_of("rep0")) << "B's rerun changed A's figures";
  EXPECT_NE(md_a.find("| 3/3 |"), std::string::npos) << md_a;

  const auto man = run_motionlab({"results", "manifest", "--db", db, "--out", (d / "manifest.json").string()});
  ASSERT_EQ(man.exit_code, 0) << man.err;
  EXPECT_NE(man.err.find("2 sweeps, 5 pinned runs"), std::string::npos) << man.err;
  const auto m = nlohmann::json::parse(read_file(d / "manifest.json"));
  EXPECT_EQ(m["format"], "motionlab-sweeps");

  // A new store from the folders and the manifest: the same rows, versions and report bytes.
  const std::string fresh = (d / "fresh.sqlite").string(), manifest = (d / "manifest.json").string();
  for (const auto& sp : {a, b}) {
    r = run_motionlab({"sweep", "collect", sp, "--db", fresh, "--archived", "--manifest", manifest});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  EXPECT_EQ(versions(fresh, "shared_a"), (std::vector<std::string>{"vA", "vA", "vA"}));
  EXPECT_EQ(versions(fresh, "shared_b"), (std::vector<std::string>{"vB", "vB"}));
  report(fresh, "rep2");
  EXPECT_EQ(read_file(d / "rep2/shared_a.md"), md_a);
  EXPECT_EQ(figures_of("rep2"), figures_of("rep0"));
  EXPECT_EQ(read_file(d / "rep2/shared_b.md"), md_b);
  const auto man2 = run_motionlab({"results", "manifest", "--db", fresh});
  EXPECT_EQ(man2.out, read_file(d / "manifest.json")) << "the new store's manifest is the first one's";

  // scripts/results.sh on a new machine: the folders and the manifest archived, the folders gone, no store;
  // the restore gives the same reports.
  const std::string script = (source_dir() / "scripts/results.sh").string(), tar = (d / "runs.tar.xz").string();
  auto sh = [&](const std::vector<std::string>& args, const std::string& store) {
    std::vector<std::string> argv{"/usr/bin/env", std::string("MOTIONLAB=") + MOTIONLAB_BIN, "RESULTS_ARCHIVE=" + tar,
                                  "RESULTS_MANIFEST=" + (d / "sh-manifest.json").string(), "RESULTS_RUNS=" + (d / "runs").string(),
                                  "MOTIONLAB_DB=" + store, "bash", script};
    argv.insert(argv.end(), args.begin(), args.end());
    return run_process(argv);
  };
  auto arch = sh({"archive", (d / "runs").string()}, db);
  ASSERT_EQ(arch.exit_code, 0) << arch.err;
  EXPECT_EQ(read_file(d / "sh-manifest.json"), read_file(d / "manifest.json"));
  fs::rename(d / "runs", d / "runs.before");
  const std::string restored = (d / "restored.sqlite").string();
  auto rest = sh({"restore"}, restored);
  ASSERT_EQ(rest.exit_code, 0) << rest.out << rest.err;
  EXPECT_NE(rest.out.find("imported 2 sweeps of"), std::string::npos) << rest.out;
  report(restored, "rep3");
  EXPECT_EQ(read_file(d / "rep3/shared_a.md"), md_a);
  EXPECT_EQ(figures_of("rep3"), figures_of("rep0"));
  EXPECT_EQ(read_file(d / "rep3/shared_b.md"), md_b);
  // A run moved aside to train again (as --rerun-on-new-code does) and not trained yet: the archive holds
  // its result under <id>.code-<version> only, and a restore leaves it pending (it counted done before).
  const std::string moved = versions_ids(db, "shared_a").back();
  fs::rename(d / "runs" / moved, d / "runs" / (moved + ".code-vA"));
  arch = sh({"archive", (d / "runs").string()}, restored);
  ASSERT_EQ(arch.exit_code, 0) << arch.err;
  const auto listed = sh({"list"}, restored).out;
  EXPECT_EQ(listed.find(moved + "\n"), std::string::npos) << listed;
  EXPECT_NE(listed.find(moved + ".code-vA\n"), std::string::npos) << listed;
  // collect: the run is pending (a local runner trains it); the sweep still reads its vA result meanwhile.
  r = run_motionlab({"sweep", "collect", a, "--db", restored, "--archived"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 runs wait for a runner: motionlab sweep run " + a), std::string::npos) << r.out;
  EXPECT_EQ(versions(restored, "shared_a"), (std::vector<std::string>{"vA", "vA", "vA"}));

  // Without the manifest: the spec's own seeds at their newest version; --code-version reads vA's results.
  const std::string plain = (d / "plain.sqlite").string();
  r = run_motionlab({"sweep", "collect", a, "--db", plain, "--archived"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(versions(plain, "shared_a"), (std::vector<std::string>{"vB", "vB"}));
  EXPECT_EQ(r.out.find("runs wait for"), std::string::npos) << r.out;
  r = run_motionlab({"sweep", "collect", a, "--db", plain, "--archived", "--code-version", "vA"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("reads code version vA for 2 of 2 runs"), std::string::npos) << r.out;
  EXPECT_EQ(versions(plain, "shared_a"), (std::vector<std::string>{"vA", "vA"}));
  r = run_motionlab({"sweep", "collect", a, "--db", plain, "--archived", "--code-version", "vZ"});
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_NE(r.err.find("--code-version: no run of sweep shared_a has a result of version 'vZ' (recorded: "), std::string::npos) << r.err;
  EXPECT_EQ(versions(plain, "shared_a"), (std::vector<std::string>{"vA", "vA"})) << "a mistyped version moved the pins";
  // The manifest of a store that knows less (no plan, one sweep), merged over the one before: nothing lost.
  const auto merged = run_motionlab({"results", "manifest", "--db", plain, "--base", manifest});
  ASSERT_EQ(merged.exit_code, 0) << merged.err;
  const auto mm = nlohmann::json::parse(merged.out);
  ASSERT_EQ(mm["sweeps"].size(), 2u) << merged.out;
  EXPECT_EQ(mm["sweeps"][0]["sequential"], m["sweeps"][0]["sequential"]);
  EXPECT_EQ(mm["sweeps"][0], m["sweeps"][0]) << "seed 2's pin and the plan, which this store lacks, are lost";
  EXPECT_EQ(mm["sweeps"][1], m["sweeps"][1]);
  EXPECT_EQ(run_motionlab({"results", "manifest", "--db", db, "--base", manifest}).out, read_file(d / "manifest.json"))
      << "merging a store's manifest over itself changes it";

  // A manifest motionlab did not write: one line naming the file and field, exit 2, no store created.
  auto bad = m;
  bad["sweeps"][0]["pins"] = {{"abc", 7}};
  d.write("bad.json", bad.dump());
  const std::string none = (d / "none.sqlite").string();
  for (const auto& [file, field] : std::vector<std::pair<std::string, std::string>>{
           {"bad.json", "sweeps[0].pins.abc: expected a code version"}, {"a.yaml", "not a JSON manifest"}}) {
    const auto e = run_motionlab({"sweep", "collect", a, "--db", none, "--archived", "--manifest", (d / file).string()});
    EXPECT_EQ(e.exit_code, 2) << e.err;
    EXPECT_EQ(e.err_lines().size(), 1u) << e.err;
    EXPECT_NE(e.err.find((d / file).string() + ": " + field), std::string::npos) << e.err;
    EXPECT_FALSE(fs::exists(none));
  }
}

// Cron-safe: while one `sweep run` of a spec holds its lock, a second one exits 0 at once naming the holder
// and touches nothing; the first finishes unaffected.
TEST(CliSweep, ASecondRunOfARunningSpecExitsAtOnceNamingTheHolder) {
  TempDir d;
  write_spec(d);
  {
    auto held = FolderLock::try_acquire(d.path(), nullptr, ".sweep-tiny.lock");
    ASSERT_TRUE(held.has_value());
    const auto r = run_motionlab(sweep_args(d, "run"));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("sweep tiny is already running (pid " + std::to_string(::getpid()) + " holds "), std::string::npos)
        << r.out;
    EXPECT_FALSE(fs::exists(d / "r.sqlite")) << "a refused invocation created the database";
    EXPECT_FALSE(fs::exists(d / "runs"));
  }
  const int a = spawn_motionlab(sweep_args(d, "run", {"--jobs", "2"}), d / "a.log");
  // Wait until the first invocation holds the lock (at most 30 s).
  for (int i = 0; i < 300; ++i) {
    if (!FolderLock::try_acquire(d.path(), nullptr, ".sweep-tiny.lock")) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  const auto second = run_motionlab(sweep_args(d, "run"));
  EXPECT_EQ(second.exit_code, 0) << second.err;
  EXPECT_NE(second.out.find("already running (pid " + std::to_string(a) + " holds "), std::string::npos) << second.out;
  int st = 0;
  EXPECT_EQ(::waitpid(pid_t(a), &st, WNOHANG), 0) << "the second invocation waited for the first to end";
  EXPECT_EQ(wait_process(a), 0) << read_file(d / "a.log");
  expect_each_run_trained_once(d);
}

TEST(CliSweep, KilledRunnerRestartedFinishesEverythingOnce) {
  TempDir d;
  write_spec(d);
  std::mt19937 rng(12345);
  for (int k = 0; k < 3; ++k) {
    const int pid = spawn_motionlab(sweep_args(d, "run", {"--jobs", "2"}), d / "kill.log");
    std::this_thread::sleep_for(std::chrono::milliseconds(std::uniform_int_distribution<int>(300, 2500)(rng)));
    ::kill(pid, SIGKILL);
    wait_process(pid);
  }
  const auto r = run_motionlab(sweep_args(d, "run", {"--jobs", "2"}));
  ASSERT_EQ(r.exit_code, 0) << r.err << read_file(d / "kill.log");
  EXPECT_NE(r.out.find("3 of 3 runs done"), std::string::npos) << r.out;
  expect_each_run_trained_once(d);
}

TEST(CliSweep, BadSpecsAndDatabasesAreRefused) {
  TempDir d;
  d.write("bad.yaml", "name: x\nbase: nowhere.yaml\n");
  auto r = run_motionlab({"sweep", "plan", (d / "bad.yaml").string(), "--db", (d / "r.sqlite").string()});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("base: no such file"), std::string::npos) << r.err;
  EXPECT_EQ(r.err_lines().size(), 1u);
  write_spec(d);
  d.write("newer.sqlite", "");
  {
    const auto p = run_motionlab(sweep_args(d, "plan"));
    ASSERT_EQ(p.exit_code, 0) << p.err;
  }
  sqlite3* h = nullptr;
  sqlite3_open((d / "r.sqlite").c_str(), &h);
  sqlite3_exec(h, "PRAGMA user_version = 99", nullptr, nullptr, nullptr);
  sqlite3_close(h);
  r = run_motionlab(sweep_args(d, "plan"));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("schema version 99 is newer"), std::string::npos) << r.err;
}

TEST(CliSweep, SubmitWritesAWorkerArrayAndCollectReleasesRunsOfEndedJobs) {
  TempDir d;
  write_spec(d);
  const fs::path db = d / "r.sqlite";
  // A dry run writes the script and submits nothing.
  auto p = run_motionlab(sweep_args(d, "submit", {"--dry-run", "--workers", "2", "--cpus-per-task", "1", "--partition", "debug",
                                                   "--time", "00:10:00", "--sbatch-arg=--mem-per-cpu=2G", "--out", (d / "slurm").string()}));
  ASSERT_EQ(p.exit_code, 0) << p.err;
  fs::path script;
  for (const auto& e : fs::recursive_directory_iterator(d / "slurm"))
    if (e.path().filename() == "submit.sh") script = e.path();
  ASSERT_FALSE(script.empty());
  const std::string sh = read_file(script);
  for (const char* line : {"#SBATCH --array=0-1\n", "#SBATCH --cpus-per-task=1\n", "#SBATCH --partition=debug\n",
                           "#SBATCH --time=00:10:00\n", "#SBATCH --mem-per-cpu=2G\n", " sweep run ", " --jobs 1 "})
    EXPECT_NE(sh.find(line), std::string::npos) << line << "\n" << sh;
  EXPECT_EQ(query_int(db, "SELECT COUNT(*) FROM submissions"), 0);
  // --gpus-per-job G: G GPUs per worker, each training data-parallel over G ranks.
  p = run_motionlab(sweep_args(d, "submit", {"--dry-run", "--workers", "1", "--gpus-per-job", "2", "--out", (d / "slurm-gpu").string()}));
  ASSERT_EQ(p.exit_code, 0) << p.err;
  for (const auto& e : fs::recursive_directory_iterator(d / "slurm-gpu"))
    if (e.path().filename() == "submit.sh") script = e.path();
  const std::string gpu_sh = read_file(script);
  for (const char* line : {"#SBATCH --gres=gpu:2\n", " --ranks-per-job 2"})
    EXPECT_NE(gpu_sh.find(line), std::string::npos) << line << "\n" << gpu_sh;

  // A submission through sbatch (a stand-in that records its arguments and answers like `sbatch --parsable`).
  d.write("sbatch", "#!/bin/sh\necho \"$@\" > " + (d / "sbatch.args").string() + "\necho '4242;cluster'\n");
  d.write("squeue-empty", "#!/bin/sh\nexit 0\n");
  d.write("squeue-running", "#!/bin/sh\necho '4243 4242 4242_0'\n");
  for (const char* f : {"sbatch", "squeue-empty", "squeue-running"}) fs::permissions(d / f, fs::perms::owner_all);
  p = run_motionlab(sweep_args(d, "submit", {"--sbatch", (d / "sbatch").string(), "--out", (d / "slurm").string()}));
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_NE(p.out.find("submitted SLURM array job 4242: 3 workers for 3 pending runs"), std::string::npos) << p.out;
  EXPECT_NE(read_file(d / "sbatch.args").find("--parsable"), std::string::npos);
  EXPECT_EQ(query_int(db, "SELECT COUNT(*) FROM submissions WHERE job_id = '4242' AND workers = 3"), 1);

  // A worker (array task 4243) holds a run on another node; while SLURM lists it, collect leaves it alone.
  sqlite3* h = nullptr;
  sqlite3_open(db.c_str(), &h);
  sqlite3_exec(h, "UPDATE runs SET state = 'running', lease_owner = 'node7:99 slurm=4243/0', heartbeat = 1e12 WHERE rowid = 1",
               nullptr, nullptr, nullptr);
  sqlite3_close(h);
  p = run_motionlab(sweep_args(d, "collect", {"--squeue", (d / "squeue-running").string()}));
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_NE(p.out.find("0 of 3 done, 1 running, 2 pending"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("SLURM job 4242 (3 workers): in the queue"), std::string::npos) << p.out;
  // Once the job has left the queue (time limit, scancel), the run goes back to pending with the reason.
  p = run_motionlab(sweep_args(d, "collect", {"--squeue", (d / "squeue-empty").string()}));
  ASSERT_EQ(p.exit_code, 0) << p.err;
  EXPECT_NE(p.out.find("0 of 3 done, 0 running, 3 pending, 0 failed, 0 diverged; 1 released"), std::string::npos) << p.out;
  EXPECT_EQ(query_int(db, "SELECT COUNT(*) FROM runs WHERE reason LIKE 'SLURM job 4243 ended%'"), 1);

  // The script itself is a worker: run as an array task would run it, it trains every pending run.
  const auto w = run_process({"env", "SLURM_JOB_ID=4250", "SLURM_CPUS_PER_TASK=1", "bash", script.string()}, d.path());
  ASSERT_EQ(w.exit_code, 0) << w.err;
  p = run_motionlab(sweep_args(d, "collect", {"--squeue", (d / "squeue-empty").string()}));
  EXPECT_NE(p.out.find("3 of 3 done"), std::string::npos) << p.out;
  expect_each_run_trained_once(d);
}

namespace {

bool slurm_cluster_up() {
  if (!std::getenv("SLURM_CONF")) return false;
  const auto r = run_process({"sinfo", "-h", "-o", "%T"});
  return r.exit_code == 0 && (r.out.find("idle") != std::string::npos || r.out.find("mix") != std::string::npos);
}

// Waits until SLURM no longer lists the job (array tasks included).
bool wait_job_gone(const std::string& job, double timeout_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    const auto q = run_process({"squeue", "-h", "-o", "%F", "-j", job});
    if (q.exit_code != 0 || q.out.find(job) == std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  return false;
}

std::string submitted_job(const std::string& out) {
  const std::string key = "submitted SLURM array job ";
  const auto at = out.find(key);
  if (at == std::string::npos) return "";
  return out.substr(at + key.size(), out.find(':', at) - at - key.size());
}

}  // namespace

// On a real SLURM cluster (scripts/test.sh starts a one-node one with scripts/slurm-local.sh when it runs
// as root with slurm-wlm installed): two workers drain the sweep, each run once; a job cancelled in the
// middle of a run leaves a lease that `collect` releases, and a second submission finishes the work.
TEST(CliSweep, OnARealSlurmClusterWorkersDrainTheSweepAndCancelledRunsComeBack) {
  if (!slurm_cluster_up()) GTEST_SKIP() << "no SLURM cluster (SLURM_CONF unset or sinfo fails)";
  TempDir d;
  write_spec(d);
  // First submission: cancelled as soon as a run is being trained.
  auto p = run_motionlab(sweep_args(d, "submit", {"--workers", "1", "--cpus-per-task", "1", "--out", (d / "slurm").string()}), d.path());
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const std::string job1 = submitted_job(p.out);
  ASSERT_FALSE(job1.empty()) << p.out;
  const auto t0 = std::chrono::steady_clock::now();
  while (query_int(d / "r.sqlite", "SELECT COUNT(*) FROM runs WHERE state = 'running'") < 1 &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(120))
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  ASSERT_EQ(run_process({"scancel", "--signal=KILL", "--full", job1}).exit_code, 0);
  ASSERT_TRUE(wait_job_gone(job1, 60));
  p = run_motionlab(sweep_args(d, "collect"), d.path());
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const int done_before = query_int(d / "r.sqlite", "SELECT COUNT(*) FROM runs WHERE state = 'done'");
  EXPECT_LT(done_before, 3) << p.out;
  EXPECT_EQ(query_int(d / "r.sqlite", "SELECT COUNT(*) FROM runs WHERE state = 'running'"), 0) << p.out;
  // Second submission: two workers finish what is left (one where the first job finished two runs before
  // its cancel landed, as a loaded machine can make it: submit never starts more workers than pending runs).
  p = run_motionlab(sweep_args(d, "submit", {"--workers", "2", "--cpus-per-task", "1", "--out", (d / "slurm").string()}), d.path());
  ASSERT_EQ(p.exit_code, 0) << p.err;
  const int workers2 = std::min(2, 3 - done_before);
  EXPECT_NE(p.out.find(": " + std::to_string(workers2) + " workers for " + std::to_string(3 - done_before)), std::string::npos)
      << p.out;
  const std::string job2 = submitted_job(p.out);
  ASSERT_FALSE(job2.empty()) << p.out;
  ASSERT_TRUE(wait_job_gone(job2, 300));
  p = run_motionlab(sweep_args(d, "collect"), d.path());
  EXPECT_NE(p.out.find("3 of 3 done"), std::string::npos) << p.out;
  EXPECT_NE(p.out.find("SLURM job " + job2 + " (" + std::to_string(workers2) + " workers): finished"), std::string::npos)
      << p.out;
  // Every run trained to the end exactly once (the cancelled one resumed from its checkpoint and dropped
  // the log lines of the epoch it redid), and every checkpoint loads.
  expect_each_run_trained_once(d);
}

// `sweep run --until-decided` on a tiny sweep with one planted effect and one null claim: a row with a
// shorter GT horizon (16 future sweeps instead of 20: every fast object's error at about 0.8x) is decided
// at the first look, and its rows get no seeds; a null claim (the losses' points subsampled to 3,000 a
// frame: another random subset, the same expected error), with a margin too narrow for equivalence, gets
// seeds up to the last look and the run stops there; so does the static claim's companion on static_far. `sweep plan --until-decided`
// estimates what it would add; the report judges the claims at the planned looks; a later plain run keeps
// the added runs.
TEST(CliSweep, UntilDecidedAddsSeedsOnlyWhereNeededAndStops) {
  TempDir d;
  d.write("tiny.yaml", "name: ud\nbase: " + (fs::path(MOTIONLAB_SOURCE_DIR) / "experiments/tiny/selfmotion_ng.yaml").string() +
                           "\noverrides:\n  data.dataset: " + synth_fixture().string() + "\n  runtime.cache_dir: " +
                           (d / "cache").string() + "\n  runtime.runs_dir: " + (d / "runs").string() + R"(
axes:
  - variants:
      - {label: "A", set: {loss.preset: chamfer_l2}}
      - {label: "B", set: {loss.preset: chamfer_l2, data.future_sweeps: 16}}
      - {label: "C", set: {loss.preset: chamfer_l1}}
      - {label: "D", set: {loss.preset: chamfer_l1, data.fg_point_cap: 3000}}
seeds: [0, 1, 2]
report:
  columns: [static.mean, fast.mean]
  claims:
    - {claim: "a shorter horizon lowers the fast error", from: A, to: B, metric: fast.mean, expect: lower}
    - {claim: "3000 loss points", from: C, to: D, metric: static.mean, expect: lower, margin: 0.001}
)");
  const auto p = run_motionlab({"data", "prepare", "--profile", "tiny", "--dataset", synth_fixture().string(),
                                "runtime.cache_dir=" + (d / "cache").string()});
  ASSERT_EQ(p.exit_code, 0) << p.err;
  // Without claims or with a bad --max-seeds: one line, nothing run.
  auto bad = run_motionlab(sweep_args(d, "run", {"--until-decided", "--max-seeds", "2"}));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--max-seeds: 2 is below the spec's own 3 seeds per row"), std::string::npos) << bad.err;
  bad = run_motionlab(sweep_args(d, "run", {"--max-seeds", "5"}));
  EXPECT_NE(bad.err.find("only with --until-decided"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(d / "runs"));

  auto r = run_motionlab(sweep_args(d, "run", {"--jobs", "2", "--until-decided", "--max-seeds", "5"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("until-decided: 2 of 3 claims undecided; adding 4 runs (C: 3 -> 5; D: 3 -> 5)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("until-decided: 1 of 3 claims decided, 2 undecided at the last look (5 seeds per row); looks at 3, 5"),
            std::string::npos) << r.out;
  EXPECT_NE(r.out.find("16 of 16 runs done"), std::string::npos) << r.out;
  const fs::path db = d / "r.sqlite";
  const auto runs_of = [&](const std::string& label) {
    return query_int(db, "SELECT COUNT(*) FROM sweep_runs w JOIN runs r ON r.run_id = w.run_id WHERE r.state = 'done' AND w.label = '" +
                             label + "'");
  };
  EXPECT_EQ(runs_of("A"), 3);
  EXPECT_EQ(runs_of("B"), 3);
  EXPECT_EQ(runs_of("C"), 5);
  EXPECT_EQ(runs_of("D"), 5);
  // Again: nothing to add, nothing trained; a plain run keeps the added runs; another plan is refused.
  r = run_motionlab(sweep_args(d, "run", {"--until-decided", "--max-seeds", "5"}));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("16 of 16 runs done (0 ran now"), std::string::npos) << r.out;
  r = run_motionlab(sweep_args(d, "run"));
  EXPECT_NE(r.out.find("16 of 16 runs done (0 ran now"), std::string::npos) << r.out;
  bad = run_motionlab(sweep_args(d, "run", {"--until-decided", "--max-seeds", "8"}));
  EXPECT_NE(bad.err.find("runs with the plan of looks at 3, 5 seeds per row"), std::string::npos) << bad.err;
  // The estimate: the null claim's rows are at the last look already.
  const auto pl = run_motionlab(sweep_args(d, "plan", {"--until-decided", "--max-seeds", "5"}));
  ASSERT_EQ(pl.exit_code, 0) << pl.err;
  EXPECT_NE(pl.out.find("until-decided: looks at 3, 5 seeds per row"), std::string::npos) << pl.out;
  EXPECT_NE(pl.out.find("undecided: 3000 loss points (static.mean)"), std::string::npos) << pl.out;
  EXPECT_NE(pl.out.find("until-decided: 2 of 3 claims undecided; about 0 more runs"), std::string::npos) << pl.out;
  // The report: the planted effect reproduced at the first look, the other undecided after two.
  const auto rep = run_motionlab({"report", "--sweep", "ud", "--db", db.string(), "--out", (d / "report").string(), "--no-figures"});
  ASSERT_EQ(rep.exit_code, 0) << rep.err;
  const std::string md = read_file(d / "report/ud.md");
  EXPECT_NE(md.find("Run with `--until-decided`: looks at 3, 5 seeds per row"), std::string::npos) << md;
  EXPECT_NE(md.find("| paired, log, 1 look | "), std::string::npos) << md;
  EXPECT_NE(md.find("**reproduced** |"), std::string::npos) << md;
  EXPECT_NE(md.find("| paired, log, 2 looks | "), std::string::npos) << md;
}

// `motionlab demo` end to end on a tiny world: it generates the spec's world (--scenes of the profile's
// generator) where it is missing, prepares its cache, runs the sweep, renders the report and ends with the
// line that says which of the demo's claims it decides; a second run trains nothing and generates nothing.
TEST(CliDemo, GeneratesRunsReportsAndNamesTheClaimsItDecides) {
  TempDir d;
  d.write("demo.yaml", "name: demo_tiny\nbase: " + (fs::path(MOTIONLAB_SOURCE_DIR) / "experiments/tiny/weakmotion_fb.yaml").string() +
                           "\noverrides:\n  data.dataset: " + (d / "world").string() + "\n  runtime.cache_dir: " + (d / "cache").string() +
                           "\n  runtime.runs_dir: " + (d / "runs").string() + "\n  model.name: selfmotionnet\n  data.annotation_ratio: 1.0" + R"(
axes:
  - variants:
      - {label: "(a) Chamfer-L2", set: {loss.preset: chamfer_l2}, reference: {static: 0.524, slow: 0.824, fast: 2.274}}
      - {label: "(h) RCCD + smooth", set: {loss.preset: rccd_smooth}, reference: {static: 0.039, slow: 0.236, fast: 1.134}}
seeds: [0, 1]
report:
  baseline: "(a) Chamfer-L2"
  claim_kind: demo
  claims:
    - {claim: "RCCD + smooth beats L2", from: "(a) Chamfer-L2", to: "(h) RCCD + smooth", metrics: [slow.mean, fast.mean]}
)");
  const std::vector<std::string> args{"demo", "--spec", (d / "demo.yaml").string(), "--scenes", "4", "--db", (d / "r.sqlite").string(),
                                      "--out", (d / "report").string(), "--jobs", "2"};
  const auto r = run_motionlab(args);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("[1/4] generating the synthetic dataset"), std::string::npos) << r.out;
  const auto synth = nlohmann::json::parse(read_file(d / "world/synth.json"));
  EXPECT_EQ(synth.value("scenes", 0), 4) << synth.dump();
  EXPECT_NE(r.out.find("4 of 4 runs done"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(d / "report/demo_tiny.md"));
  // The last line: the claims, each decided one with its verdict, the others named.
  const auto lines = split(r.out, '\n');
  std::string last;
  for (const auto& l : lines)
    if (!l.empty()) last = l;
  EXPECT_EQ(last.rfind("claims: ", 0), 0u) << r.out;
  EXPECT_NE(last.find(" of 2 decided (q < 0.05)"), std::string::npos) << last;
  EXPECT_NE(last.find("RCCD + smooth beats L2 on slow"), std::string::npos) << last;
  EXPECT_NE(last.find("RCCD + smooth beats L2 on fast"), std::string::npos) << last;
  const auto again = run_motionlab(args);
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("synthetic dataset " + (d / "world").string() + ": present"), std::string::npos) << again.out;
  EXPECT_NE(again.out.find("(0 ran now, 4 already done)"), std::string::npos) << again.out;
}

// A run that failed (here: a GPU asked for where the build has none, a bad-input exit: not retried) stays
// failed on the next `sweep run`, and trains again under --rerun-failed with its attempts counted afresh.
TEST(CliSweep, RerunFailedTrainsAFailedRunAgain) {
  TempDir d;
  write_spec(d);
  std::string spec = read_file(d / "tiny.yaml");
  spec.replace(spec.find("\naxes:"), 0, "\n  runtime.device: cuda");
  d.write("tiny.yaml", spec);
  auto r = run_motionlab(sweep_args(d, "run", {"--threads-per-job", "1"}));
  if (r.out.find("3 of 3 runs done") != std::string::npos) GTEST_SKIP() << "a GPU is visible: nothing fails";
  EXPECT_NE(r.out.find("0 of 3 runs done (3 ran now, 0 already done), 3 failed"), std::string::npos) << r.out << r.err;
  r = run_motionlab(sweep_args(d, "run", {"--threads-per-job", "1"}));
  EXPECT_NE(r.out.find("(0 ran now, 0 already done), 3 failed"), std::string::npos) << r.out << r.err;
  r = run_motionlab(sweep_args(d, "run", {"--threads-per-job", "1", "--rerun-failed"}));
  EXPECT_NE(r.out.find("(3 ran now, 0 already done), 3 failed"), std::string::npos) << r.out << r.err;
  EXPECT_NE(r.err.find("3 failed run(s) train again (--rerun-failed)"), std::string::npos) << r.err;
  EXPECT_EQ(query_int(d / "r.sqlite", "SELECT MAX(attempts) FROM runs"), 1);
}
