#include "core/cpu.hpp"

#include <dlfcn.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace motionlab {

namespace {

// oneDNN's dnnl_cpu_isa_t values (2.x) for the levels a CPU of this decade reports.
std::string isa_name(int v) {
  switch (v) {
    case 0x1: return "sse41";
    case 0x3: return "avx";
    case 0x7: return "avx2";
    case 0x407: return "avx2_vnni";
    case 0x27: return "avx512_core";
    case 0x67: return "avx512_core_vnni";
    case 0xe7: return "avx512_core_bf16";
    case 0x3e7: return "avx512_core_amx";
    default: {
      char buf[16];
      std::snprintf(buf, sizeof buf, "0x%x", v);
      return buf;
    }
  }
}

// The ISA oneDNN says it uses (its cap ONEDNN_MAX_CPU_ISA applied), when libdnnl is in this process (the
// torch binaries link it); empty otherwise.
std::string onednn_effective_isa() {
  using Fn = int (*)();
  if (auto* f = reinterpret_cast<Fn>(::dlsym(RTLD_DEFAULT, "dnnl_get_effective_cpu_isa"))) return isa_name(f());
  return "";
}

std::string derived_isa(const CpuInfo& c) {
  if (c.has("amx_bf16")) return "avx512_core_amx";
  if (c.has("avx512_bf16")) return "avx512_core_bf16";
  if (c.has("avx512f")) return "avx512_core";
  if (c.has("avx2")) return "avx2";
  return "sse41";
}

}  // namespace

bool CpuInfo::has(const std::string& feature) const {
  return std::find(features.begin(), features.end(), feature) != features.end();
}

std::string CpuInfo::kind() const { return model + " / " + onednn_isa; }

std::string CpuInfo::summary() const {
  std::string f;
  for (const auto& x : features) f += (f.empty() ? "" : ", ") + x;
  return model + " (" + (f.empty() ? "no AVX2" : f) + "; oneDNN " + onednn_isa + "; bf16 " +
         (native_bf16() ? "native" : "emulated") + ")";
}

nlohmann::json CpuInfo::to_json() const {
  return {{"model", model}, {"features", features}, {"onednn_isa", onednn_isa}, {"onednn_isa_source", onednn_isa_source},
          {"native_bf16", native_bf16()}, {"kind", kind()}};
}

CpuInfo parse_cpuinfo(const std::string& text, const std::string& onednn_isa) {
  CpuInfo c;
  std::istringstream in(text);
  std::string model, flags;
  for (std::string line; std::getline(in, line);) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string key = line.substr(0, colon);
    key.erase(key.find_last_not_of(" \t") + 1);
    std::string value = line.substr(colon + 1);
    value.erase(0, value.find_first_not_of(" \t"));
    if (key == "model name" && model.empty()) model = value;
    if (key == "flags" && flags.empty()) flags = value;
  }
  c.model = model.empty() ? "unknown" : model;
  std::istringstream fs(flags);
  std::vector<std::string> all;
  for (std::string w; fs >> w;) all.push_back(w);
  for (const char* f : {"avx2", "avx512f", "avx512_bf16", "amx_bf16"})
    if (std::find(all.begin(), all.end(), f) != all.end()) c.features.push_back(f);
  c.onednn_isa = onednn_isa.empty() ? derived_isa(c) : onednn_isa;
  c.onednn_isa_source = onednn_isa.empty() ? "cpu flags" : "oneDNN";
  return c;
}

const CpuInfo& cpu_info() {
  static const CpuInfo info = [] {
    std::ifstream f("/proc/cpuinfo");
    std::ostringstream s;
    s << f.rdbuf();
    CpuInfo c = parse_cpuinfo(s.str(), onednn_effective_isa());
    // Without libdnnl in the process (the torch-free `motionlab`), the level oneDNN would take: the flags'
    // level under the cap a user set, as oneDNN applies ONEDNN_MAX_CPU_ISA (or its old name) when it loads.
    const char* cap = std::getenv("ONEDNN_MAX_CPU_ISA");
    if (!cap) cap = std::getenv("DNNL_MAX_CPU_ISA");
    if (c.onednn_isa_source == "cpu flags" && cap) {
      std::string lower(cap);
      for (auto& ch : lower) ch = char(std::tolower(static_cast<unsigned char>(ch)));
      const auto& levels = cpu_isa_levels();
      const auto at = std::find(levels.begin(), levels.end(), lower);
      const auto have = std::find(levels.begin(), levels.end(), c.onednn_isa);
      if (at != levels.end() && at < have) c.onednn_isa = lower;
    }
    return c;
  }();
  return info;
}

const std::vector<std::string>& cpu_isa_levels() {
  static const std::vector<std::string> levels{"sse41", "avx", "avx2", "avx512_core", "avx512_core_vnni", "avx512_core_bf16",
                                               "avx512_core_amx"};
  return levels;
}

void pin_cpu_isa(const std::string& isa) {
  if (isa.empty() || isa == "auto") return;
  const auto& levels = cpu_isa_levels();
  const auto rank = [&](const std::string& x) { return int(std::find(levels.begin(), levels.end(), x) - levels.begin()); };
  if (rank(isa) >= int(levels.size())) throw InputError("runtime.cpu_isa: unknown level '" + isa + "'");
  // What the CPU offers, from its flags (vnni is not among the flags read: counted as avx512_core's).
  std::ifstream f("/proc/cpuinfo");
  std::ostringstream text;
  text << f.rdbuf();
  const CpuInfo flags = parse_cpuinfo(text.str());
  const int top = std::max(rank(flags.onednn_isa), flags.has("avx512f") ? rank("avx512_core_vnni") : 0);
  if (rank(isa) > top)
    throw InputError("runtime.cpu_isa: " + isa + " is above what this CPU offers (" + flags.onednn_isa + ", " + flags.model + ")");
  std::string upper = isa;
  for (auto& ch : upper) ch = char(std::toupper(static_cast<unsigned char>(ch)));
  ::setenv("ONEDNN_MAX_CPU_ISA", upper.c_str(), 1);
  ::setenv("DNNL_MAX_CPU_ISA", upper.c_str(), 1);
  ::setenv("ATEN_CPU_CAPABILITY", rank(isa) >= rank("avx512_core") ? "avx512" : isa == "avx2" ? "avx2" : "default", 1);
  const std::string effective = onednn_effective_isa();
  if (!effective.empty() && effective != isa)
    throw InputError("runtime.cpu_isa: asked for " + isa + ", but oneDNN uses " + effective +
                     " (its ISA was fixed before the pin; set ONEDNN_MAX_CPU_ISA in the environment instead)");
}

std::string cpu_kind_of(const nlohmann::json& provenance) {
  if (!provenance.is_object() || !provenance.contains("cpu") || !provenance["cpu"].is_object()) return "";
  return provenance["cpu"].value("kind", "");
}

}  // namespace motionlab
