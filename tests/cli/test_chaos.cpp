// Chaos: a sweep of 6 tiny runs (--jobs 2) is SIGKILLed again and again at seeded random moments (the
// runner soon after its start, or one of its training children while it trains, then the runner), and
// restarted each time; then it finishes. It must end exactly as the same
// sweep run without interruption: every run done once in the store, one folder per run and nothing half
// written, the same metrics to the last digit, and a byte-identical report.
//
// Kills from outside count as attempts, so the sweep runs with --max-attempts 1000 (a preemptible
// cluster's setting; the default of 2 marks a run failed after its second kill).
// MOTIONLAB_CHAOS_KILLS sets the number of kills (CI default 8; the full check is 24:
//   MOTIONLAB_CHAOS_KILLS=24 build/release/tests/motionlab_cli_tests --gtest_filter='Chaos.*'),
// MOTIONLAB_CHAOS_SEED the seed of the kill schedule. Every kill is logged (time, victim) in the test output.
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "core/fs.hpp"
#include "core/strings.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::test;
namespace fs = std::filesystem;

namespace {

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : fallback;
}

// A sweep rooted in `root`: its own runs folder and database, the shared cache.
void write_spec(const fs::path& root, const fs::path& cache) {
  fs::create_directories(root);
  std::ofstream(root / "chaos.yaml") << "name: chaos\nbase: "
                                     << (source_dir() / "experiments/tiny/selfmotion_ng.yaml").string()
                                     << "\noverrides:\n  data.dataset: " << synth_fixture().string()
                                     << "\n  runtime.cache_dir: " << cache.string()
                                     << "\n  runtime.runs_dir: " << (root / "runs").string() << R"(
axes:
  - variants:
      - {label: "Chamfer-L2", set: {loss.preset: chamfer_l2}}
      - {label: "RCCD + smooth", set: {loss.preset: rccd_smooth}}
seeds: [0, 1, 2]
report: {baseline: "Chamfer-L2"}
)";
}

std::vector<std::string> run_args(const fs::path& root) {
  return {"sweep", "run", (root / "chaos.yaml").string(), "--db", (root / "r.sqlite").string(), "--jobs", "2",
          "--threads-per-job", "1", "--stale-after", "2", "--max-attempts", "1000"};
}

// Rows of a query, one string per row (columns joined by '|', reals with every digit).
std::vector<std::string> rows(const fs::path& db, const std::string& sql) {
  sqlite3* h = nullptr;
  std::vector<std::string> out;
  if (sqlite3_open_v2(db.c_str(), &h, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    sqlite3_close(h);
    return {"<cannot open " + db.string() + ">"};
  }
  sqlite3_stmt* s = nullptr;
  sqlite3_prepare_v2(h, sql.c_str(), -1, &s, nullptr);
  while (s && sqlite3_step(s) == SQLITE_ROW) {
    std::string row;
    for (int c = 0; c < sqlite3_column_count(s); ++c) {
      if (c) row += "|";
      if (sqlite3_column_type(s, c) == SQLITE_FLOAT) {
        char b[40];
        std::snprintf(b, sizeof b, "%.17g", sqlite3_column_double(s, c));
        row += b;
      } else if (const unsigned char* t = sqlite3_column_text(s, c)) {
        row += reinterpret_cast<const char*>(t);
      }
    }
    out.push_back(row);
  }
  sqlite3_finalize(s);
  sqlite3_close(h);
  return out;
}

// Processes whose parent is `pid` (the runner's training children).
std::vector<int> children_of(int pid) {
  std::vector<int> out;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string name = e.path().filename().string();
    if (name.find_first_not_of("0123456789") != std::string::npos) continue;
    std::ifstream st(e.path() / "stat");
    std::string line;
    if (!std::getline(st, line)) continue;
    const auto close = line.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(line.substr(close + 2));
    char state = 0;
    int ppid = 0;
    rest >> state >> ppid;
    if (ppid == pid) out.push_back(std::stoi(name));
  }
  return out;
}

// Whether `pid` has exited (a zombie not yet reaped, or gone).
bool ended(int pid) {
  std::ifstream st("/proc/" + std::to_string(pid) + "/stat");
  std::string line;
  if (!std::getline(st, line)) return true;
  const auto close = line.rfind(')');
  return close == std::string::npos || close + 2 >= line.size() || line[close + 2] == 'Z';
}

// Everything below the runs folder except the logs, whose timestamps differ (one entry per folder and file).
std::vector<std::string> run_tree(const fs::path& runs) {
  std::vector<std::string> out;
  for (auto it = fs::recursive_directory_iterator(runs); it != fs::recursive_directory_iterator(); ++it)
    out.push_back(fs::relative(it->path(), runs).string());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

TEST(Chaos, ASweepKilledAgainAndAgainEndsAsIfNeverInterrupted) {
  TempDir d;
  const int kills = env_int("MOTIONLAB_CHAOS_KILLS", 8);
  const int seed = env_int("MOTIONLAB_CHAOS_SEED", 20261218);
  const fs::path calm = d / "calm", chaos = d / "chaos";
  write_spec(calm, d / "cache");
  write_spec(chaos, d / "cache");

  // The uninterrupted sweep (it also prepares the shared cache).
  const auto ref = run_motionlab(run_args(calm), calm);
  ASSERT_EQ(ref.exit_code, 0) << ref.out << ref.err;
  ASSERT_NE(ref.out.find("6 of 6 runs done"), std::string::npos) << ref.out;

  std::mt19937 rng{static_cast<std::uint32_t>(seed)};
  int killed_runner = 0, killed_child = 0, finished_early = 0;
  for (int k = 0; k < kills; ++k) {
    const int pid = spawn_motionlab(run_args(chaos), chaos / "runner.log");
    const bool child = std::uniform_int_distribution<int>(0, 2)(rng) > 0;  // two kills in three hit a child
    int wait_ms = std::uniform_int_distribution<int>(150, 2500)(rng);
    std::string victim = "runner";
    int target = pid;
    if (child) {
      // A child is killed while it trains: wait (at most 20 s) until the runner has started one, then a
      // random moment into its training.
      std::vector<int> kids;
      for (int t = 0; t < 1000 && !ended(pid) && (kids = children_of(pid)).empty(); ++t)
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      wait_ms = std::uniform_int_distribution<int>(0, 1500)(rng);
      std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
      kids = children_of(pid);
      if (!kids.empty()) {
        target = kids[std::uniform_int_distribution<std::size_t>(0, kids.size() - 1)(rng)];
        victim = "child " + std::to_string(target);
      }
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(wait_ms));
    }
    const bool alive = ::kill(target, SIGKILL) == 0;
    if (target != pid) {
      // The runner goes on without that child (the run is retried); stop it too before the next round.
      std::this_thread::sleep_for(std::chrono::milliseconds(std::uniform_int_distribution<int>(0, 800)(rng)));
      ::kill(pid, SIGKILL);
    }
    const int rc = wait_process(pid);
    if (!alive || rc == 0) ++finished_early;
    else if (target == pid) ++killed_runner;
    else ++killed_child;
    std::printf("chaos kill %2d: %s after %4d ms%s\n", k + 1, victim.c_str(), wait_ms,
                target == pid ? "" : " of its training (then the runner)");
  }
  std::printf("chaos: %d kills of the runner, %d of a training child, %d rounds where the sweep had ended\n", killed_runner,
              killed_child, finished_early);

  const auto fin = run_motionlab(run_args(chaos), chaos);
  ASSERT_EQ(fin.exit_code, 0) << fin.out << fin.err << read_file(chaos / "runner.log");
  ASSERT_NE(fin.out.find("6 of 6 runs done"), std::string::npos) << fin.out;

  // Every run done exactly once, each with one folder and nothing half-written.
  EXPECT_EQ(rows(chaos / "r.sqlite", "SELECT state, COUNT(*) FROM runs GROUP BY state"), std::vector<std::string>{"done|6"});
  EXPECT_EQ(rows(chaos / "r.sqlite", "SELECT COUNT(DISTINCT run_id) FROM results"), std::vector<std::string>{"6"});
  const auto calm_tree = run_tree(calm / "runs"), chaos_tree = run_tree(chaos / "runs");
  std::vector<std::string> extra;
  std::set_difference(chaos_tree.begin(), chaos_tree.end(), calm_tree.begin(), calm_tree.end(), std::back_inserter(extra));
  std::vector<std::string> unexpected;
  for (const auto& p : extra)  // a checkpoint set aside by a kill is the only allowed difference
    if (p.find(".corrupt") == std::string::npos) unexpected.push_back(p);
  EXPECT_TRUE(unexpected.empty()) << "files the calm sweep does not have: " << join(unexpected, ", ");
  for (const auto& p : chaos_tree) EXPECT_EQ(p.find(".tmp"), std::string::npos) << p;

  // The same numbers, and the same report.
  const std::string q = "SELECT run_id, split, name, value FROM metrics ORDER BY run_id, split, name";
  const auto want = rows(calm / "r.sqlite", q), got = rows(chaos / "r.sqlite", q);
  EXPECT_GT(want.size(), 6u * 10);
  EXPECT_EQ(got, want);
  for (const fs::path& root : {calm, chaos}) {
    const auto r = run_motionlab({"report", "--sweep", "chaos", "--db", (root / "r.sqlite").string(), "--out",
                                  (root / "report").string(), "--no-figures"},
                                 root);
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  for (const char* f : {"chaos.md", "chaos.tex", "chaos.html"})
    EXPECT_EQ(read_file(chaos / "report" / f), read_file(calm / "report" / f)) << f;
}
