// Hostile input through the executable (issue 38) beyond the one-line cases of the bad-input catalogue: the
// generated SLURM script of a spec at a hostile path keeps every word a word (bash -n, and the script run
// with its `exec` replaced by a printout), a hostile spec name is refused before anything is written and an
// accepted one writes inside its output folders only, a store that another process keeps locked costs one
// busy timeout and one line, and SIGTERM / SIGINT end `data prepare`, `data synth`, `train` and `sweep run`
// cleanly (exit 143 / 130, one line, no temp file, state resumable; the next run also removes what a
// SIGKILL left).
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/fs.hpp"
#include "core/strings.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::test;
namespace fs = std::filesystem;

namespace {

std::string tiny_spec(const std::string& name, const TempDir& d, int seeds = 1) {
  std::string s = "name: " + name + "\nbase: " + (source_dir() / "experiments/tiny/selfmotion_ng.yaml").string() +
                  "\noverrides:\n  data.dataset: " + synth_fixture().string() + "\n  runtime.cache_dir: " + (d / "cache").string() +
                  "\n  runtime.runs_dir: " + (d / "runs").string() + "\nseeds: [";
  for (int k = 0; k < seeds; ++k) s += (k ? ", " : "") + std::to_string(k);
  return s + "]\n";
}

std::vector<std::string> files_below(const fs::path& root) {
  std::vector<std::string> out;
  if (!fs::exists(root)) return out;
  for (const auto& e : fs::recursive_directory_iterator(root)) out.push_back(fs::relative(e.path(), root).string());
  std::sort(out.begin(), out.end());
  return out;
}

// Polls until `pred` holds (true) or `seconds` pass (false).
bool wait_for(const std::function<bool()>& pred, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pred();
}


// Some run folder below `runs` has logged an epoch (train.jsonl is not empty).
bool an_epoch_logged(const fs::path& runs) {
  if (!fs::exists(runs)) return false;
  for (const auto& e : fs::directory_iterator(runs))
    if (fs::exists(e.path() / "train.jsonl") && fs::file_size(e.path() / "train.jsonl") > 0) return true;
  return false;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  for (const auto& l : split(text, '\n'))
    if (!l.empty()) out.push_back(l);
  return out;
}

// The last line of a log that starts with "error: ".
std::string error_line(const std::string& log) {
  std::string last;
  for (const auto& l : lines_of(log))
    if (l.rfind("error: ", 0) == 0) last = l;
  return last;
}

}  // namespace

// A spec (and its database) in a folder whose name is full of shell syntax: the script passes bash -n, and
// run with its exec replaced by a printout it prints every argument as one word and runs nothing injected.
TEST(CliHostile, TheSlurmScriptOfAHostilePathKeepsEveryWordAWord) {
  TempDir d;
  const std::string weird = "we ird'$(touch INJECTED1)`touch INJECTED2`;touch INJECTED3;\"$HOME\\";
  fs::create_directories(d / weird);
  d.write(weird + "/tiny.yaml", tiny_spec("hostile_path", d));
  const fs::path spec = d / weird / "tiny.yaml", db = d / weird / "r.sqlite";
  const auto p = run_motionlab({"sweep", "submit", spec.string(), "--db", db.string(), "--dry-run", "--workers", "1", "--out",
                                (d / "slurm").string(), "--sbatch-arg=--comment=a;b"},
                               d.path());
  ASSERT_EQ(p.exit_code, 0) << p.err;
  fs::path script;
  for (const auto& e : fs::recursive_directory_iterator(d / "slurm"))
    if (e.path().filename() == "submit.sh") script = e.path();
  ASSERT_FALSE(script.empty());
  const auto syntax = run_process({"/bin/bash", "-n", script.string()});
  EXPECT_EQ(syntax.exit_code, 0) << syntax.err << read_file(script);
  // The same script with `exec` printing its words, one per line, run in the sandbox.
  std::string sh = read_file(script);
  const auto at = sh.find("\nexec ");
  ASSERT_NE(at, std::string::npos) << sh;
  sh.replace(at, 6, "\nprintf '%s\\n' ");
  d.write("printout.sh", sh);
  const auto run = run_process({"/bin/bash", (d / "printout.sh").string()}, d.path());
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const auto words = lines_of(run.out);
  ASSERT_GE(words.size(), 6u) << run.out;
  EXPECT_EQ(words[1], "sweep");
  EXPECT_EQ(words[3], fs::absolute(spec).string());
  EXPECT_EQ(words[5], fs::absolute(db).string());
  for (const char* f : {"INJECTED1", "INJECTED2", "INJECTED3"}) {
    EXPECT_FALSE(fs::exists(d / f)) << f;
    EXPECT_FALSE(fs::exists(d / weird / f)) << f;
  }
}

// Hostile names are refused with one line and nothing written; an accepted name writes only inside the
// folders it was given (the results folder, --out of submit and of report).
TEST(CliHostile, ASpecNameNeverLeadsAWriteOutOfItsFolders) {
  TempDir d;
  fs::create_directories(d / "work");
  for (const std::string name : {"\"a\\nb\"", "../../out", "/etc/x", ".hidden", "\"$(touch X)\"", "\"a b\"", "\"-rf\""}) {
    d.write("work/h.yaml", tiny_spec(name, d));
    const auto before = files_below(d.path());
    const auto p = run_motionlab({"sweep", "submit", (d / "work/h.yaml").string(), "--db", (d / "work/results/r.sqlite").string(),
                                  "--dry-run", "--out", (d / "work/slurm").string()},
                                 d / "work");
    EXPECT_EQ(p.exit_code, 2) << name << ": " << p.out << p.err;
    EXPECT_EQ(p.err_lines().size(), 1u) << p.err;
    EXPECT_NE(p.err.find("name"), std::string::npos) << p.err;
    EXPECT_EQ(files_below(d.path()), before) << name;
  }
  d.write("work/h.yaml", tiny_spec("fine.name-1", d));
  const auto outside_before = files_below(d.path());
  auto p = run_motionlab({"sweep", "submit", (d / "work/h.yaml").string(), "--db", (d / "work/results/r.sqlite").string(), "--dry-run",
                          "--out", (d / "work/slurm").string()},
                         d / "work");
  ASSERT_EQ(p.exit_code, 0) << p.err;
  for (const auto& f : files_below(d.path())) {
    if (std::find(outside_before.begin(), outside_before.end(), f) != outside_before.end()) continue;
    const bool ok = f.rfind("work/results", 0) == 0 || f.rfind("work/slurm", 0) == 0;
    EXPECT_TRUE(ok) << "written outside its folders: " << f;
  }
}

TEST(CliHostile, AReportBesideAHeldLockEndsWithinTheBusyTimeoutInOneLine) {
  TempDir d;
  const fs::path db = d / "r.sqlite";
  // A store in rollback-journal mode (as the sqlite3 shell or an older tool leaves it) whose writer holds an
  // exclusive lock: readers are blocked too.
  {
    sqlite3* h = nullptr;
    ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
    sqlite3_exec(h, "CREATE TABLE t(x); PRAGMA user_version = 0;", nullptr, nullptr, nullptr);
    sqlite3_close(h);
  }
  sqlite3* holder = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &holder), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(holder, "BEGIN EXCLUSIVE; INSERT INTO t VALUES (1);", nullptr, nullptr, nullptr), SQLITE_OK);
  ::setenv("MOTIONLAB_DB_BUSY_TIMEOUT", "2", 1);
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = run_motionlab({"report", "--db", db.string(), "--out", (d / "report").string()});
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ::unsetenv("MOTIONLAB_DB_BUSY_TIMEOUT");
  sqlite3_exec(holder, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(holder);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  ASSERT_EQ(r.err_lines().size(), 1u) << r.err;
  EXPECT_NE(r.err.find("r.sqlite: locked by another process for more than 2 s"), std::string::npos) << r.err;
  EXPECT_LT(s, 2.0 + 8.0) << "more than the busy timeout (plus the start of the process)";
  EXPECT_FALSE(fs::exists(d / "report"));
}

// data prepare: SIGTERM between samples ends it with 143 and one line, no temp file, the manifest still
// "building"; the next prepare builds the rest. Temp files a SIGKILL left (dead writers) are removed by it.
TEST(CliHostile, SigtermStopsPrepareCleanlyAndTheNextPrepareFinishes) {
  TempDir d;
  const fs::path cache = d / "cache";
  const std::vector<std::string> args{"data", "prepare", "--profile", "tiny", "--dataset", synth_fixture().string(), "--out",
                                      cache.string(), "--threads", "1"};
  const int pid = spawn_motionlab(args, d / "prepare.log");
  ASSERT_TRUE(wait_for([&] { return fs::exists(cache / "samples") && !fs::is_empty(cache / "samples"); }, 60)) << read_file(d / "prepare.log");
  ::kill(pid, SIGTERM);
  const int rc = wait_process(pid);
  const std::string log = read_file(d / "prepare.log");
  if (rc == 0) GTEST_SKIP() << "the prepare finished before the signal landed";
  EXPECT_EQ(rc, 143) << log;
  EXPECT_NE(error_line(log).find("stopped by SIGTERM: data prepare: "), std::string::npos) << log;
  for (const auto& f : files_below(cache)) EXPECT_EQ(f.find(".tmp"), std::string::npos) << f;
  EXPECT_NE(read_file(cache / "manifest.json").find("\"building\""), std::string::npos);
  // What a SIGKILL would leave: temp files of a gone writer, in both name forms.
  const std::string dead = std::to_string(dead_pid());
  std::string one;
  for (const auto& e : fs::directory_iterator(cache / "samples")) one = e.path().filename().string();
  write_file_atomic(cache / "samples" / ("." + one + ".tmp" + dead + "_9"), "half");
  write_file_atomic(cache / "samples" / (one + ".tmp-" + dead), "half");
  const auto r = run_motionlab(args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(read_file(cache / "manifest.json").find("\"complete\""), std::string::npos);
  for (const auto& f : files_below(cache)) EXPECT_EQ(f.find(".tmp"), std::string::npos) << f;
}

// data synth: SIGINT ends it with 130, the output folder not created, no partial dataset left beside it; a
// partial dataset of a killed synth (its pid gone) is removed by the next one.
TEST(CliHostile, SigintStopsSynthCleanlyAndTheNextSynthRemovesAKilledOnesLeftovers) {
  TempDir d;
  const fs::path out = d / "ds";
  const int pid = spawn_motionlab({"data", "synth", "--out", out.string(), "--profile", "tiny", "--scenes", "12", "--threads", "1"},
                                  d / "synth.log");
  ASSERT_TRUE(wait_for([&] {
    for (const auto& f : files_below(d.path()))
      if (f.rfind(".ds.tmp-", 0) == 0 && f.find("sweeps/LIDAR_TOP/") != std::string::npos) return true;
    return false;
  }, 60)) << read_file(d / "synth.log");
  ::kill(pid, SIGINT);
  const int rc = wait_process(pid);
  if (rc == 0) GTEST_SKIP() << "the synth finished before the signal landed";
  EXPECT_EQ(rc, 130) << read_file(d / "synth.log");
  EXPECT_NE(error_line(read_file(d / "synth.log")).find("stopped by SIGINT: data synth: "), std::string::npos);
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(d.path())) EXPECT_EQ(e.path().filename().string().find(".ds.tmp-"), std::string::npos);
  // A killed synth's partial dataset.
  const fs::path left = d / (".ds.tmp-" + std::to_string(dead_pid()));
  fs::create_directories(left / "sweeps");
  const auto r = run_motionlab({"data", "synth", "--out", out.string(), "--profile", "tiny", "--scenes", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(left));
  EXPECT_TRUE(fs::exists(out / "synth.json"));
}

// sweep run: SIGTERM to the runner passes on to its training child, which stops at its next batch; the run is
// pending again without an attempt counted, the runner exits 143 with one line, and the next `sweep run`
// finishes every run (the stopped one resumed from its last epoch).
TEST(CliHostile, SigtermStopsASweepAndItsTrainingAndTheNextRunFinishes) {
  TempDir d;
  d.write("s.yaml", tiny_spec("stoppable", d, 2));
  ASSERT_EQ(prepare_tiny_cache(d / "cache").exit_code, 0);
  const fs::path db = d / "r.sqlite";
  const std::vector<std::string> args{"sweep", "run", (d / "s.yaml").string(), "--db", db.string(), "--max-attempts", "1"};
  const int pid = spawn_motionlab(args, d / "run.log");
  // Wait until the first run has finished an epoch (its log has a line).
  ASSERT_TRUE(wait_for([&] { return an_epoch_logged(d / "runs"); }, 120)) << read_file(d / "run.log");
  ::kill(pid, SIGTERM);
  const int rc = wait_process(pid);
  const std::string log = read_file(d / "run.log");
  if (rc == 0) GTEST_SKIP() << "the sweep finished before the signal landed";
  EXPECT_EQ(rc, 143) << log;
  EXPECT_NE(error_line(log).find("stopped by SIGTERM: sweep stoppable: "), std::string::npos) << log;
  // With --max-attempts 1 a counted attempt would have failed the run: it is pending.
  const auto st = run_motionlab({"sweep", "status", (d / "s.yaml").string(), "--db", db.string()});
  EXPECT_EQ(st.out.find("failed"), std::string::npos) << st.out;
  for (const auto& e : fs::recursive_directory_iterator(d / "runs"))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  const auto r = run_motionlab(args);
  ASSERT_EQ(r.exit_code, 0) << r.err << read_file(d / "run.log");
  EXPECT_NE(r.out.find("2 of 2 runs done"), std::string::npos) << r.out;
}

// train --nproc 2: SIGTERM to the launcher is passed on to its ranks, which stop at their next batch; the
// launcher exits 143, the run is resumable, and the same command finishes it.
TEST(CliHostile, SigtermToATwoRankTrainingStopsItsRanksAndTheRunResumes) {
  TempDir d;
  ASSERT_EQ(prepare_tiny_cache(d / "cache").exit_code, 0);
  const std::vector<std::string> args{"train", (source_dir() / "experiments/tiny/selfmotion_ng.yaml").string(),
                                      "data.dataset=" + synth_fixture().string(), "runtime.cache_dir=" + (d / "cache").string(),
                                      "runtime.runs_dir=" + (d / "runs").string(), "runtime.threads=2", "--nproc", "2",
                                      "train.epochs=4", "train.milestones=[2]"};
  const int pid = spawn_motionlab(args, d / "ddp.log");
  ASSERT_TRUE(wait_for([&] { return an_epoch_logged(d / "runs"); }, 120)) << read_file(d / "ddp.log");
  ::kill(pid, SIGTERM);
  const auto t0 = std::chrono::steady_clock::now();
  const int rc = wait_process(pid);
  const std::string log = read_file(d / "ddp.log");
  if (rc == 0) GTEST_SKIP() << "the training finished before the signal landed";
  EXPECT_EQ(rc, 143) << log;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 60.0) << log;
  EXPECT_NE(log.find("stopped by SIGTERM"), std::string::npos) << log;
  const auto r = run_motionlab({args.begin(), args.end()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("resuming motion from epoch"), std::string::npos) << r.err;
}
