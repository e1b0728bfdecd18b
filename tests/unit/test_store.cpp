// The results store: atomic claims, idempotent imports, schema versions and migrations, results per
// code version.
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


// A sweep's pins: each sweep of a shared run reads the version pinned for it, also while the run is pending
// again; a pin whose result is not stored, or no pin, reads the run's newest where it is done. The table and
// the wide view agree, and a store without pins has no sweep_versions table at all.
TEST(Store, EachSweepReadsThePinnedVersionOfASharedRun) {
  test::TempDir d;
  const fs::path db = d / "r.sqlite";
  store::Store s(db);
  for (const char* sweep : {"a", "b"}) {
    s.upsert_sweep(sweep, nlohmann::json{{"name", sweep}, {"title", sweep}, {"report", {{"columns", {"static.mean"}}}}});
    for (int i = 0; i < 2; ++i) s.add_sweep_run(sweep, "run" + std::to_string(i), "g", 0, "row", i, nlohmann::json::object());
  }
  auto finish = [&](int i, const std::string& version, double stat, bool current = true) {
    const fs::path dir = d / (version + std::to_string(i));
    fs::create_directories(dir);
    write_file_atomic(dir / "metrics.json", nlohmann::json{{"split", "test"}, {"static", {{"count", 5}, {"mean", stat}, {"median", stat}}}}.dump());
    write_file_atomic(dir / "status.json", nlohmann::json{{"state", "done"}, {"provenance", {{"code_version", version}}}}.dump());
    return s.import_run("run" + std::to_string(i), dir, current);
  };
  for (int i = 0; i < 2; ++i) EXPECT_EQ(finish(i, "A", 0.10), "A");
  s.prepare_sweep_results();
  EXPECT_EQ(report::build_table(db, "a").rows[0].cells[0].mean, 0.10);
  EXPECT_EQ(s.pinned_versions("a").size(), 0u);
  {
    sqlite3* h = s.handle();
    sqlite3_stmt* q = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(h, "SELECT COUNT(*) FROM sqlite_master WHERE name = 'sweep_versions'", -1, &q, nullptr), SQLITE_OK);
    ASSERT_EQ(sqlite3_step(q), SQLITE_ROW);
    EXPECT_EQ(sqlite3_column_int(q, 0), 0) << "a store without pins got the table";
    sqlite3_finalize(q);
  }
  for (int i = 0; i < 2; ++i) s.pin_version("a", "run" + std::to_string(i), "A");
  // b trains run0 and run1 again at B; a result of C moved aside (not current) adds a version, not the newest.
  for (int i = 0; i < 2; ++i) finish(i, "B", 0.30), s.pin_version("b", "run" + std::to_string(i), "B");
  EXPECT_EQ(finish(0, "C", 0.50, false), "C");
  EXPECT_EQ(s.run("run0")->version, "B");
  EXPECT_NEAR(report::build_table(db, "a").rows[0].cells[0].mean, 0.10, 1e-12);
  EXPECT_NEAR(report::build_table(db, "b").rows[0].cells[0].mean, 0.30, 1e-12);
  // Pending again (b's --rerun-on-new-code): a still reads A; b, pinned to B, reads B until a new result.
  s.reset("run1");
  EXPECT_EQ(report::build_table(db, "a").rows[0].cells[0].values.size(), 2u);
  // A pin to C (moved aside) reads C; a pin to a version with no result reads the newest where done.
  s.pin_version("a", "run0", "C");
  s.pin_version("a", "run1", "Z");
  const auto t = report::build_table(db, "a");
  ASSERT_EQ(t.rows[0].cells[0].values.size(), 1u) << "run1 is pending and its pin has no result";
  EXPECT_NEAR(t.rows[0].cells[0].values[0], 0.50, 1e-12);
  std::ostringstream csv;
  s.export_results(csv, "csv", "a", "test");
  EXPECT_NE(csv.str().find(",C,test"), std::string::npos) << csv.str();
  const auto m = s.manifest();
  ASSERT_EQ(m["sweeps"].size(), 2u);
  EXPECT_EQ(m["sweeps"][0]["pins"]["run0"], "C");
  EXPECT_EQ(m["sweeps"][1]["pins"]["run1"], "B");
}

// The wide view for analysis tools: one row per sweep, run and split, the config keys that differ between
// runs as columns (a key left at its default is absent from the canonical config: NULL), every metric a
// column, and the same rows through export_results as CSV and JSON lines. Plain SQL: a connection without
// motionlab's functions (as pandas opens the file) reads it.
TEST(Store, TheResultsViewHasOneRowPerRunAndSplitWithItsAxesAndMetrics) {
  test::TempDir d;
  const fs::path db = d / "r.sqlite";
  store::Store a(db);
  a.upsert_sweep("s", nlohmann::json{{"name", "s"}});
  const nlohmann::json c0 = {{"method", "weakmotion_fb"}, {"loss", {{"phi", 0.005}}}, {"seed", 0}, {"train", {{"milestones", {1, 2}}}}};
  nlohmann::json c1 = c0;
  c1["loss"]["phi"] = 0.02, c1["loss"]["penalty_warmup_epochs"] = 2, c1["seed"] = 1;
  a.add_sweep_run("s", "runA", "gA", 0, "paper", 0, c0);
  a.add_sweep_run("s", "runB", "gB", 1, "L1, start", 1, c1);
  a.add_sweep_run("s", "runC", "gC", 2, "pending row", 0, c1);  // never finished: no row
  for (const auto& [id, slow] : {std::pair<std::string, double>{"runA", 0.5}, {"runB", 0.25}}) {
    d.write(id + "/metrics.json", R"({"split": "test", "static": {"count": 5, "mean": 0.1, "median": 0.0},
      "slow": {"count": 2, "mean": )" + std::to_string(slow) + R"(, "median": 0.4}, "fast": {"count": 1, "mean": 2.0, "median": 2.0},
      "val": {"static": {"count": 1, "mean": 0.2, "median": 0.2}}})");
    d.write(id + "/status.json", R"({"state": "done"})");
    a.import_run(id, d / id);
  }
  sqlite3* raw = nullptr;
  ASSERT_EQ(sqlite3_open_v2(db.c_str(), &raw, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  sqlite3_stmt* s = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(raw, R"(SELECT run_id, split, label, "loss.phi", "loss.penalty_warmup_epochs", "slow.mean", "static.mean"
                                      FROM results_wide ORDER BY run_id, split)", -1, &s, nullptr), SQLITE_OK)
      << sqlite3_errmsg(raw);
  std::vector<std::string> rows;
  while (sqlite3_step(s) == SQLITE_ROW) {
    std::string r;
    for (int c = 0; c < 7; ++c) {
      const auto* t = sqlite3_column_text(s, c);
      r += (c ? "|" : "") + std::string(t ? reinterpret_cast<const char*>(t) : "NULL");
    }
    rows.push_back(r);
  }
  sqlite3_finalize(s);
  sqlite3_close(raw);
  EXPECT_EQ(rows, (std::vector<std::string>{"runA|test|paper|0.005|NULL|0.5|0.1", "runA|val|paper|0.005|NULL|NULL|0.2",
                                             "runB|test|L1, start|0.02|2|0.25|0.1", "runB|val|L1, start|0.02|2|NULL|0.2"}));
  // Keys equal in every run (method, train.milestones) are no columns.
  std::ostringstream csv, jsonl;
  EXPECT_EQ(a.export_results(csv, "csv", "s", "test"), 2u);
  std::istringstream lines(csv.str());
  std::string header, first, second;
  std::getline(lines, header), std::getline(lines, first), std::getline(lines, second);
  EXPECT_EQ(header.rfind("sweep,row,label,seed,run_id,state,version,split,loss.penalty_warmup_epochs,loss.phi,", 0), 0u) << header;
  EXPECT_EQ(header.find("method"), std::string::npos) << header;
  EXPECT_NE(second.find(",\"L1, start\",1,runB,done,"), std::string::npos) << second;  // a comma in a label is quoted
  EXPECT_EQ(a.export_results(jsonl, "jsonl", "", "val"), 2u);
  const auto j = nlohmann::json::parse(jsonl.str().substr(0, jsonl.str().find('\n')));
  EXPECT_EQ(j["run_id"], "runA");
  EXPECT_TRUE(j["loss.penalty_warmup_epochs"].is_null());
  EXPECT_DOUBLE_EQ(j["static.mean"].get<double>(), 0.2);
  EXPECT_NE(test::input_error_of([&] { a.export_results(csv, "csv", "nope"); }).find("no sweep 'nope' (sweeps: s)"), std::string::npos);
  EXPECT_NE(test::input_error_of([&] { a.export_results(csv, "xml"); }).find("csv or jsonl"), std::string::npos);
}
