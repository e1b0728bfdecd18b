// Hostile input at the library level (issue 38; the executable's side is the bad-input catalogue): the name
// rule and a property test that a spec name can never lead a path out of its folder, readers that refuse
// what is no regular file or too large before reading, a cache writer that follows no planted link, the
// stale temp files of killed writers, the YAML guard, the strict number syntax, a store that another
// process keeps locked, and the spec limits.
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <random>

#include "core/config/node.hpp"
#include "core/config/schema.hpp"
#include "config/experiment.hpp"
#include "core/config/yaml_guard.hpp"
#include "core/fs.hpp"
#include "core/strings.hpp"
#include "data/cache.hpp"
#include "data/prepare.hpp"
#include "store/store.hpp"
#include "sweep/spec.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using motionlab::test::TempDir;
namespace fs = std::filesystem;

namespace {


// `inner` lies inside `outer` (both made absolute and normal, no symlinks involved).
bool inside(const fs::path& outer, const fs::path& inner) {
  const auto o = fs::absolute(outer).lexically_normal(), i = fs::absolute(inner).lexically_normal();
  const auto rel = i.lexically_relative(o);
  return !rel.empty() && *rel.begin() != ".." && !rel.is_absolute();
}

}  // namespace

TEST(Names, TheRuleAcceptsPlainNamesOnly) {
  for (const char* ok : {"table6_cpu", "demo", "Table-7.v2", "0abc", "a"}) EXPECT_EQ(name_problem(ok), "") << ok;
  for (const char* bad : {"", ".hidden", "-rf", "..", "../x", "a/b", "a b", "a\nb", "a;b", "$(x)", "a`b`", "a'b", "n\xc3\xa4me"})
    EXPECT_NE(name_problem(bad), "") << bad;
  EXPECT_NE(name_problem(std::string(kMaxNameLength + 1, 'a')), "");
  EXPECT_EQ(name_problem(std::string(kMaxNameLength, 'a')), "");
  // The message stays one line and printable, whatever the name holds.
  const std::string msg = test::input_error_of([] { check_name("name", "a\nb\x01\xff"); });
  EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  EXPECT_NE(msg.find("\\x0a"), std::string::npos) << msg;
  EXPECT_EQ(one_line("a\nb\r\0c"), "a\\nb\\r");
  EXPECT_EQ(one_line(std::string("x\0y", 3)), "x\\x00y");
}

// Property: for random names, from an alphabet rich in path and shell characters, a spec is accepted
// exactly when the name follows the rule, and every path the tool derives from an accepted name (the
// runner's lock file, the SLURM folder, the report files and figure folders, the figures' temp folder)
// stays inside the folder it belongs to.
TEST(Names, NoSpecNameLeadsAPathOutOfItsFolder) {
  TempDir d;
  d.write("base.yaml", "method: selfmotion_ng\nprofile: tiny\n");
  const std::string valid = "abcXYZ019._-";
  const std::string hostile = valid + "/\\ $`'\";&|<>*?~!#%()[]{}:,=+@^\n\t\r\xc3\xa4\x01\x7f";
  std::mt19937 rng(38);
  int accepted = 0, refused = 0;
  for (int i = 0; i < 2000; ++i) {
    std::string name;
    const int len = 1 + int(rng() % 12);
    const std::string& alphabet = rng() % 2 ? valid : hostile;
    for (int k = 0; k < len; ++k) name += alphabet[rng() % alphabet.size()];
    if (rng() % 8 == 0) name = (rng() % 2 ? "../" : "./") + name;
    // The name as a YAML double-quoted string (escapes for quotes, backslashes and control bytes).
    std::string q = "\"";
    for (const char ch : name) {
      const auto c = static_cast<unsigned char>(ch);
      if (ch == '"' || ch == '\\') q += std::string("\\") + ch;
      else if (c < 0x20 || c == 0x7f) {
        char buf[8];
        std::snprintf(buf, sizeof buf, "\\x%02x", c);
        q += buf;
      } else q += ch;
    }
    q += "\"";
    d.write("spec.yaml", "name: " + q + "\nbase: base.yaml\n");
    bool ok = true;
    std::string parsed;
    try {
      parsed = sweep::read_sweep(d / "spec.yaml").name;
    } catch (const InputError& e) {
      ok = false;
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos) << e.what();
    }
    EXPECT_EQ(ok, name_problem(name).empty()) << "name '" << one_line(name) << "'";
    if (!ok) {
      ++refused;
      continue;
    }
    ++accepted;
    EXPECT_EQ(parsed, name);
    const fs::path results = d / "results", out = d / "report", slurm = d / "results/slurm";
    for (const auto& [folder, p] : std::vector<std::pair<fs::path, fs::path>>{
             {results, results / (".sweep-" + name + ".lock")},
             {slurm, slurm / (name + "-20261219-000000")},
             {out, out / (name + ".md")},
             {out, out / (name + ".html")},
             {out / "figures", out / "figures" / name},
             {out / "figures", out / "figures" / ("." + name + ".tmp-123")}})
      EXPECT_TRUE(inside(folder, p) && p.parent_path().lexically_normal() == folder.lexically_normal())
          << one_line(p.string());
  }
  EXPECT_GT(accepted, 50);
  EXPECT_GT(refused, 500);
}

TEST(Readers, RefuseWhatIsNoRegularFileOrTooLargeBeforeReading) {
  TempDir d;
  ASSERT_EQ(::mkfifo((d / "fifo").c_str(), 0644), 0);
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NE(test::input_error_of([&] { read_file(d / "fifo"); }).find("is a FIFO, expected a regular file"), std::string::npos);
  EXPECT_NE(test::input_error_of([&] { read_file("/dev/zero"); }).find("character device"), std::string::npos);
  EXPECT_NE(test::input_error_of([&] { read_file(d.path()); }).find("is a directory"), std::string::npos);
  EXPECT_NE(test::input_error_of([&] { read_file(d / "none"); }).find("no such file"), std::string::npos);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0) << "a FIFO blocked";
  // The size is checked before reading: a sparse file of 1 TiB costs nothing.
  {
    std::ofstream(d / "sparse").put('x');
    ASSERT_EQ(::truncate((d / "sparse").c_str(), off_t(1) << 40), 0);
    const std::string m = test::input_error_of([&] { read_file(d / "sparse"); });
    EXPECT_NE(m.find("1024.0 GiB, larger than the 1.0 GiB this reader accepts"), std::string::npos) << m;
  }
  d.write("small", "12345");
  EXPECT_EQ(read_file(d / "small", 5), "12345");
  EXPECT_NE(test::input_error_of([&] { read_file(d / "small", 4); }).find("larger than the 4 bytes"), std::string::npos);
  // A cache entry that is a FIFO is named, not waited on.
  ASSERT_EQ(::mkfifo((d / "x.mlc").c_str(), 0644), 0);
  EXPECT_NE(test::input_error_of([&] { data::CacheFile::open(d / "x.mlc", "", false); }).find("FIFO"), std::string::npos);
  // An output that is a folder or a FIFO is refused; a new or regular file is fine.
  EXPECT_NE(test::input_error_of([&] { check_output_file(d.path(), "--out"); }).find("--out: "), std::string::npos);
  EXPECT_NE(test::input_error_of([&] { check_output_file(d / "fifo", "--out"); }).find("FIFO"), std::string::npos);
  EXPECT_EQ(test::input_error_of([&] { check_output_file(d / "small", "--out"); }), "<no error>");
  EXPECT_EQ(test::input_error_of([&] { check_output_file(d / "new.json", "--out"); }), "<no error>");
}

TEST(AtomicWrite, ACacheWriterFollowsNoLinkPlantedAtATempName) {
  TempDir d;
  d.write("victim", "precious");
  // The names the cache writer used before (<entry>.tmp-<pid>) and write_file_atomic's pattern.
  ASSERT_EQ(::symlink((d / "victim").c_str(), (d.path().string() + "/e.mlc.tmp-" + std::to_string(::getpid())).c_str()), 0);
  data::CacheWriter w;
  w.add("a", std::vector<std::uint8_t>{1, 2, 3}, {3});
  w.write(d / "e.mlc", "hash", nlohmann::json::object());
  EXPECT_EQ(read_file(d / "victim"), "precious");
  EXPECT_EQ(data::CacheFile::open(d / "e.mlc", "hash", true).config_hash(), "hash");
  // A planted link at the lock file's name is not followed either.
  ASSERT_EQ(::symlink((d / "victim").c_str(), (d / ".lock").c_str()), 0);
  EXPECT_THROW(FolderLock::try_acquire(d.path()), RuntimeFailure);
  EXPECT_EQ(read_file(d / "victim"), "precious");
}

TEST(AtomicWrite, TempFilesOfDeadWritersGoThoseOfLiveOnesStay) {
  TempDir d;
  const std::string dead = std::to_string(test::dead_pid()), live = std::to_string(::getpid());
  d.write(".s1.mlc.tmp" + dead + "_77", "half");  // write_file_atomic's name, writer gone
  d.write("s2.mlc.tmp-" + dead, "half");          // the old cache writer's name, writer gone
  d.write(".s3.mlc.tmp" + live + "_1", "being written");
  d.write("s4.mlc.tmp-" + live, "being written");
  d.write("notes.tmp-" + dead, "a user's file");
  EXPECT_EQ(remove_stale_temp_files(d.path(), true), 2);
  for (const auto& gone : {".s1.mlc.tmp" + dead + "_77", "s2.mlc.tmp-" + dead}) EXPECT_FALSE(fs::exists(d / gone)) << gone;
  for (const auto& kept : {".s3.mlc.tmp" + live + "_1", "s4.mlc.tmp-" + live, "notes.tmp-" + dead}) EXPECT_TRUE(fs::exists(d / kept)) << kept;
}

TEST(YamlGuard, OneDocumentNoDuplicatesBoundedExpansionAndDepth) {
  using config::parse_yaml;
  auto err = [](const std::string& text) { return test::input_error_of([&] { parse_yaml(text, "f.yaml"); }); };
  EXPECT_NE(err("a: 1\n---\nb: 2\n").find("f.yaml:2: a second YAML document"), std::string::npos) << err("a: 1\n---\nb: 2\n");
  EXPECT_NE(err("a: 1\nb: 2\na: 3\n").find("f.yaml:3: a: duplicate key"), std::string::npos);
  EXPECT_NE(err(std::string("a: 1\nb: 2\0\n", 11)).find("f.yaml:2: a NUL byte"), std::string::npos);
  EXPECT_NE(err("\"a\\0b\": 1\n").find("NUL"), std::string::npos);
  std::string bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 7; ++i) {
    bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int k = 0; k < 10; ++k) bomb += (k ? ", *a" : "*a") + std::to_string(i - 1);
    bomb += "]\n";
  }
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NE(err(bomb).find("alias expansion"), std::string::npos) << err(bomb);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
  // Aliases that expand within the limit are fine.
  EXPECT_EQ(err("a: &x [1, 2]\nb: *x\n"), "<no error>");
  std::string deep = "a: ";
  for (int k = 0; k < 70; ++k) deep += "[";
  for (int k = 0; k < 70; ++k) deep += "]";
  EXPECT_NE(err(deep + "\n").find("nested deeper than 64"), std::string::npos);
  EXPECT_NE(err(std::string(config::kMaxYamlBytes + 1, '#')).find("MiB accepted"), std::string::npos);
}

TEST(Numbers, DecimalSyntaxOnly) {
  double d = 0;
  for (const char* ok : {"1", "-2.5", "+3", ".5", "5.", "1e-4", "1.5E+3"}) EXPECT_TRUE(config::parse_number(ok, d)) << ok;
  for (const char* bad : {"0x1p-10", "0x10", "inf", "nan", "infinity", " 1", "1 ", "1e", "e5", ".", "1_000", "1e400"})
    EXPECT_FALSE(config::parse_number(bad, d)) << bad;
  std::int64_t i = 0;
  EXPECT_TRUE(config::parse_number("-12", i));
  EXPECT_FALSE(config::parse_number("1.0", i));
  EXPECT_FALSE(config::parse_number("0x10", i));
  EXPECT_FALSE(config::parse_number("99999999999999999999", i));
}

TEST(SpecLimits, SeedsAndJobsAreBoundedBeforeAnythingIsBuilt) {
  TempDir d;
  d.write("base.yaml", "method: selfmotion_ng\nprofile: tiny\n");
  auto err = [&](const std::string& body) {
    d.write("s.yaml", "name: s\nbase: base.yaml\n" + body);
    return test::input_error_of([&] { sweep::expand(sweep::read_sweep(d / "s.yaml")); });
  };
  EXPECT_NE(err("seeds: [2147483648]\n").find("not a seed"), std::string::npos);
  EXPECT_EQ(err("seeds: [2147483647]\n"), "<no error>");
  EXPECT_NE(err("seeds: [3, 3]\n").find("seed 3 is listed twice"), std::string::npos);
  EXPECT_NE(err("axes:\n  - grid: {train.epochs: [1, 2]}\n  - grid: {train.epochs: [1, 2]}\n").find("are the same run"), std::string::npos);
  // 200 x 200 rows: refused with the count, at once.
  std::string grid = "axes:\n  - grid:\n";
  for (const char* k : {"train.epochs", "train.batch_size"}) {
    grid += std::string("      ") + k + ": [";
    for (int v = 1; v <= 200; ++v) grid += (v > 1 ? ", " : "") + std::to_string(v);
    grid += "]\n";
  }
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_NE(err(grid).find("expands to 4e+04 jobs"), std::string::npos) << err(grid);
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
}

// A store that another process keeps locked: one error line within the busy timeout, not a hang; a store
// in WAL mode at this schema is still read beside the lock holder.
TEST(StoreBusy, AHeldLockCostsOneBusyTimeoutAndOneLine) {
  TempDir d;
  ::setenv("MOTIONLAB_DB_BUSY_TIMEOUT", "1", 1);
  const fs::path db = d / "m.sqlite";
  { store::Store s(db); s.upsert_sweep("a", {{"name", "a"}}); }
  sqlite3* holder = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &holder), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(holder, "BEGIN EXCLUSIVE; UPDATE sweeps SET updated = 1;", nullptr, nullptr, nullptr), SQLITE_OK);
  {
    store::Store reader(db);  // WAL, current schema: opened without a write
    EXPECT_EQ(reader.sweeps(), std::vector<std::string>{"a"});
    const auto t0 = std::chrono::steady_clock::now();
    try {
      reader.upsert_sweep("b", {{"name", "b"}});
      ADD_FAILURE() << "a write beside a held lock went through";
    } catch (const RuntimeFailure& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("m.sqlite: locked by another process for more than 1 s"), std::string::npos) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos);
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_GE(s, 0.9);
    EXPECT_LT(s, 5.0) << "the retries outlived the busy timeout";
  }
  sqlite3_exec(holder, "ROLLBACK", nullptr, nullptr, nullptr);
  sqlite3_close(holder);
  ::unsetenv("MOTIONLAB_DB_BUSY_TIMEOUT");
}

// A damaged or hand-edited cache manifest names its field (it once escaped as a JSON library exception), and
// an entry cannot name a file outside the cache.
TEST(CacheManifest, AMissingFieldOrAnEntryOutsideTheCacheIsNamed) {
  TempDir d;
  d.write("manifest.json", R"({"config_hash": "h", "state": "complete"})");
  std::string m = test::input_error_of([&] { data::open_cache(d.path(), "h"); });
  EXPECT_NE(m.find("manifest.json: splits: missing"), std::string::npos) << m;
  d.write("manifest.json", R"({"config_hash": "h", "state": "complete", "splits": {"test": [{"name": "a", "scene": 0, "k": 1, "file": "../../etc/passwd"}]}})");
  m = test::input_error_of([&] { data::open_cache(d.path(), "h"); });
  EXPECT_NE(m.find("splits.test[0].file: '../../etc/passwd' lies outside the cache folder"), std::string::npos) << m;
  d.write("manifest.json", R"({"config_hash": "h", "state": "complete", "splits": {"test": [{"name": 5, "scene": 0, "k": 1, "file": "samples/a.mlc"}]}})");
  m = test::input_error_of([&] { data::open_cache(d.path(), "h"); });
  EXPECT_NE(m.find("splits.test[0]: malformed manifest"), std::string::npos) << m;
  d.write("manifest.json", R"([1, 2])");
  EXPECT_NE(test::input_error_of([&] { data::open_cache(d.path(), "h"); }).find("not a cache manifest"), std::string::npos);
}

// Every numeric key has a finite range on both sides (a value is also always finite: parse_number).
TEST(ConfigKeys, EveryNumericKeyHasAFiniteRange) {
  int numeric = 0;
  for (const auto& k : config::list_keys<config::ExperimentConfig>()) {
    if (k.type.find("integer") == std::string::npos && k.type.find("number") == std::string::npos) continue;
    ++numeric;
    EXPECT_TRUE(k.type.find(" in [") != std::string::npos || k.type.find(" in (") != std::string::npos) << k.key << ": " << k.type;
  }
  EXPECT_GT(numeric, 40);
}

// Files whose size fstat does not know (/proc) are read to their end, still within the limit.
TEST(Readers, AProcFileIsReadWholeAndTheLimitHolds) {
  const std::string c = read_file("/proc/self/status");
  EXPECT_NE(c.find("Pid:"), std::string::npos) << c.size();
  EXPECT_NE(test::input_error_of([] { read_file("/proc/self/status", 16); }).find("larger than the 16 bytes"), std::string::npos);
}
