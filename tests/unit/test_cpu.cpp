// The CPU recorded with every result: model, the features that change numbers or speed, the oneDNN ISA.
#include <gtest/gtest.h>

#include "core/cpu.hpp"
#include "core/fs.hpp"
#include "core/provenance.hpp"
#include "report/compare.hpp"
#include "report/report.hpp"
#include "store/store.hpp"
#include "support/testing.hpp"

using namespace motionlab;

TEST(Cpu, ModelFeaturesAndTheIsaComeFromCpuinfo) {
  const std::string amd =
      "processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC\nflags\t\t: fpu sse4_2 avx fma avx2 bmi2\n\n"
      "processor\t: 1\nmodel name\t: other\nflags\t\t: avx512f\n";
  const CpuInfo a = parse_cpuinfo(amd);
  EXPECT_EQ(a.model, "AMD EPYC");
  EXPECT_EQ(a.features, std::vector<std::string>{"avx2"});  // the first processor's flags only
  EXPECT_EQ(a.onednn_isa, "avx2");
  EXPECT_EQ(a.onednn_isa_source, "cpu flags");
  EXPECT_FALSE(a.native_bf16());
  EXPECT_EQ(a.kind(), "AMD EPYC / avx2");
  EXPECT_EQ(a.summary(), "AMD EPYC (avx2; oneDNN avx2; bf16 emulated)");
  const CpuInfo x = parse_cpuinfo("model name : Intel(R) Xeon(R) Platinum 8480+\nflags : avx2 avx512f avx512_bf16 amx_bf16 amx_tile\n");
  EXPECT_EQ(x.features, (std::vector<std::string>{"avx2", "avx512f", "avx512_bf16", "amx_bf16"}));
  EXPECT_EQ(x.onednn_isa, "avx512_core_amx");
  EXPECT_TRUE(x.native_bf16());
  const CpuInfo s = parse_cpuinfo("model name : Intel(R) Xeon(R)\nflags : avx2 avx512f\n", "avx512_core");
  EXPECT_EQ(s.onednn_isa_source, "oneDNN");
  EXPECT_FALSE(s.native_bf16());
  EXPECT_EQ(parse_cpuinfo("").model, "unknown");
  // Recorded in the provenance of every run, and read back from it.
  const auto j = provenance().to_json();
  ASSERT_TRUE(j.contains("cpu"));
  EXPECT_EQ(cpu_kind_of(j), cpu_info().kind());
  EXPECT_EQ(cpu_kind_of(nlohmann::json{{"git_sha", "abc"}}), "");
}

// A report names the CPU kind of its results, and every kind with its count when they are mixed; results of
// before the CPU was recorded leave the report as it was.
TEST(Cpu, AReportNamesItsResultsCpuKindsAndFlagsAMix) {
  test::TempDir d;
  const std::filesystem::path db = d / "r.sqlite";
  auto table_with = [&](const std::vector<nlohmann::json>& provenances) {
    std::filesystem::remove_all(d / "runs");
    std::filesystem::remove(db);
    store::Store s(db);
    s.upsert_sweep("s", nlohmann::json{{"name", "s"}, {"title", "T"}});
    for (std::size_t i = 0; i < provenances.size(); ++i) {
      const std::string id = "run" + std::to_string(i);
      s.add_sweep_run("s", id, "g", 0, "row", int(i), nlohmann::json::object());
      const auto dir = d / "runs" / id;
      std::filesystem::create_directories(dir);
      write_file_atomic(dir / "metrics.json", nlohmann::json{{"static", {{"count", 5}, {"mean", 0.1}, {"median", 0.1}}}}.dump());
      write_file_atomic(dir / "status.json", nlohmann::json{{"state", "done"}, {"provenance", provenances[i]}}.dump());
      s.import_run(id, dir);
    }
    return report::build_table(db, "s");
  };
  const nlohmann::json old{{"code_version", "A"}};
  const nlohmann::json amd{{"code_version", "A"}, {"cpu", {{"kind", "AMD EPYC / avx2"}}}};
  const nlohmann::json xeon{{"code_version", "A"}, {"cpu", {{"kind", "Intel Xeon / avx512_core"}}}};
  EXPECT_EQ(report::cpu_note(table_with({old, old})), "");
  const auto one = table_with({amd, amd});
  EXPECT_EQ(report::cpu_note(one), "CPU: AMD EPYC / avx2 (every run).");
  EXPECT_NE(report::render_markdown(one).find("\nCPU: AMD EPYC / avx2 (every run).\n"), std::string::npos);
  const std::string mixed = report::cpu_note(table_with({amd, xeon, xeon, old}));
  EXPECT_EQ(mixed.rfind("CPUs mixed: not recorded (1 run), AMD EPYC / avx2 (1 run), Intel Xeon / avx512_core (2 runs).", 0), 0u) << mixed;
}

TEST(Cpu, ACompareOfTwoVersionsOnTwoCpusSaysSo) {
  test::TempDir d;
  const std::filesystem::path db = d / "r.sqlite";
  {
    store::Store s(db);
    s.upsert_sweep("s", nlohmann::json{{"name", "s"}, {"title", "T"}});
    for (int i = 0; i < 2; ++i) s.add_sweep_run("s", "run" + std::to_string(i), "g", 0, "row", i, nlohmann::json::object());
    auto finish = [&](int i, const std::string& version, const std::string& kind) {
      const auto dir = d / (version + std::to_string(i));
      std::filesystem::create_directories(dir);
      write_file_atomic(dir / "metrics.json", nlohmann::json{{"static", {{"count", 5}, {"mean", 0.1 + 0.01 * i}, {"median", 0.1}}}}.dump());
      write_file_atomic(dir / "status.json",
                        nlohmann::json{{"state", "done"}, {"provenance", {{"code_version", version}, {"cpu", {{"kind", kind}}}}}}.dump());
      s.import_run("run" + std::to_string(i), dir);
    };
    for (int i = 0; i < 2; ++i) finish(i, "A", "AMD EPYC / avx2");
    for (int i = 0; i < 2; ++i) finish(i, "B", "Intel Xeon / avx512_core");
    for (int i = 0; i < 2; ++i) finish(i, "C", "Intel Xeon / avx512_core");
  }
  const std::string mixed = report::render_comparison(report::compare_versions(db, "s", "A..B"));
  EXPECT_NE(mixed.find("**Mixed CPUs**: A ran on AMD EPYC / avx2 (2); B on Intel Xeon / avx512_core (2)."), std::string::npos) << mixed;
  EXPECT_EQ(report::render_comparison(report::compare_versions(db, "s", "B..C")).find("Mixed CPUs"), std::string::npos);
}
