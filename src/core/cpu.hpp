// The CPU a result is computed on: its model, the ISA features that change a run's numbers or speed
// (AVX2, AVX-512F, AVX512-BF16, AMX), and the ISA oneDNN dispatches its convolutions to. Recorded in every
// run's provenance, so results of different CPU kinds are never compared without a word.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace motionlab {

struct CpuInfo {
  std::string model;                  // /proc/cpuinfo "model name" ("unknown" when there is none)
  std::vector<std::string> features;  // those of avx2, avx512f, avx512_bf16, amx_bf16 the CPU has
  std::string onednn_isa;             // e.g. "avx2", "avx512_core", "avx512_core_bf16"
  std::string onednn_isa_source;      // "oneDNN" (asked through its API) or "cpu flags" (derived: no oneDNN here)
  bool has(const std::string& feature) const;
  // bf16 in hardware (AVX512-BF16 or AMX); without it oneDNN emulates bf16 (slower than fp32 here).
  bool native_bf16() const { return has("avx512_bf16") || has("amx_bf16"); }
  // What results are compared by: "<model> / <oneDNN ISA>".
  std::string kind() const;
  std::string summary() const;  // "AMD EPYC (avx2; oneDNN avx2; bf16 emulated)"
  nlohmann::json to_json() const;
};

// This machine's CPU (read once).
const CpuInfo& cpu_info();

// Parses the text of /proc/cpuinfo (the first processor's model name and flags); `onednn_isa` as given, else
// derived from the flags. For tests.
CpuInfo parse_cpuinfo(const std::string& text, const std::string& onednn_isa = "");

// `runtime.cpu_isa`: caps the ISA oneDNN and ATen dispatch to (ONEDNN_MAX_CPU_ISA, ATEN_CPU_CAPABILITY), so
// that runs on two CPU kinds compute alike (docs/reference.md, "CPUs"). "auto" does nothing. Must run before
// the first torch operation and before cpu_info(): both libraries fix their ISA on first use. InputError when
// this CPU lacks the level, or when oneDNN then reports another ISA (it was fixed before the pin).
void pin_cpu_isa(const std::string& isa);
// The levels runtime.cpu_isa takes, lowest first (after "auto").
const std::vector<std::string>& cpu_isa_levels();

// The kind recorded in a run's provenance ("" for runs recorded before the CPU was).
std::string cpu_kind_of(const nlohmann::json& provenance);

}  // namespace motionlab
