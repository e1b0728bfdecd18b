// The CPU recorded with every result: model, the features that change numbers or speed, the oneDNN ISA.
#include <gtest/gtest.h>

#include "core/cpu.hpp"
#include "core/provenance.hpp"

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
