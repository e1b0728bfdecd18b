// `motionlab sweep plan|run|status` and `report` as a user runs them on a tiny sweep: done runs are skipped,
// two concurrent runners never execute a run twice, and a runner killed (SIGKILL) at random moments and
// restarted ends with every run done exactly once and loadable checkpoints.
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <random>
#include <thread>

#include "core/fs.hpp"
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
  expect_each_run_trained_once(d);
}

TEST(CliSweep, TwoConcurrentRunnersExecuteEachRunOnce) {
  TempDir d;
  write_spec(d);
  const int a = spawn_motionlab(sweep_args(d, "run", {"--threads-per-job", "1"}), d / "a.log");
  const int b = spawn_motionlab(sweep_args(d, "run", {"--threads-per-job", "1"}), d / "b.log");
  EXPECT_EQ(wait_process(a), 0) << read_file(d / "a.log");
  EXPECT_EQ(wait_process(b), 0) << read_file(d / "b.log");
  expect_each_run_trained_once(d);
  EXPECT_EQ(query_int(d / "r.sqlite", "SELECT MAX(attempts) FROM runs"), 1);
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
