#include "core/provenance.hpp"

#include <unistd.h>

#include <cstdlib>

#include "motionlab_version.h"
#ifdef MOTIONLAB_WITH_TORCH
#include <torch/version.h>
#endif

namespace motionlab {

nlohmann::json Provenance::to_json() const {
  return {{"version", version},   {"git_sha", git_sha},   {"git_dirty", git_dirty}, {"git_diff_sha256", git_diff_sha256},
          {"code_version", code_version}, {"libtorch", libtorch}, {"compiler", compiler}, {"host", host},
          {"cpu", cpu.to_json()}};
}

Provenance provenance() {
  Provenance p;
  p.version = MOTIONLAB_VERSION;
  p.git_sha = MOTIONLAB_GIT_SHA;
  p.git_dirty = MOTIONLAB_GIT_DIRTY != 0;
  p.git_diff_sha256 = MOTIONLAB_GIT_DIFF_SHA256;
  if (const char* v = std::getenv("MOTIONLAB_CODE_VERSION"); v && *v) {
    p.code_version = v;
  } else {
    p.code_version = p.git_sha.empty() || p.git_sha == "unknown" ? "unknown" : p.git_sha.substr(0, 12);
    if (p.git_dirty && !p.git_diff_sha256.empty()) p.code_version += "+" + p.git_diff_sha256.substr(0, 12);
  }
#ifdef MOTIONLAB_WITH_TORCH
  p.libtorch = TORCH_VERSION;
#else
  p.libtorch = "none";
#endif
#if defined(__clang__)
  p.compiler = "clang " __clang_version__;
#elif defined(__GNUC__)
  p.compiler = "gcc " __VERSION__;
#else
  p.compiler = "unknown";
#endif
  char host[256] = {0};
  if (::gethostname(host, sizeof host - 1) == 0) p.host = host;
  p.cpu = cpu_info();
  return p;
}

std::string git_diff() { return reinterpret_cast<const char*>(kMotionlabGitDiff); }

std::string version_line() {
  const Provenance p = provenance();
  std::string sha = p.git_sha.size() > 12 ? p.git_sha.substr(0, 12) : p.git_sha;
  return "motionlab " + p.version + " (git " + sha + (p.git_dirty ? ", dirty" : "") + ") LibTorch " + p.libtorch;
}

std::string capabilities_text(int gpus, bool gloo, bool nccl) {
  std::string out = "devices: cpu";
  out += gpus > 0 ? ", cuda (" + std::to_string(gpus) + (gpus == 1 ? " GPU)" : " GPUs)") : " (no GPU visible)";
  std::string dp;
  if (gloo) dp = "gloo";
  if (nccl) dp += std::string(dp.empty() ? "" : ", ") + "nccl";
  return out + "; data-parallel: " + (dp.empty() ? "none (rebuild with libgloo-dev)" : dp);
}

}  // namespace motionlab
