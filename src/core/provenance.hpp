// Where a result came from: motionlab version and git state, LibTorch, compiler, host, CPU.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "core/cpu.hpp"

namespace motionlab {

struct Provenance {
  std::string version, git_sha, libtorch, compiler, host;
  bool git_dirty = false;
  std::string git_diff_sha256;  // a dirty tree: SHA-256 of `git diff HEAD` at build time; else empty
  // The code version results are kept under: the git sha's first 12 digits, plus "+" and the diff hash's
  // first 12 for a dirty tree ("unknown" without git). $MOTIONLAB_CODE_VERSION replaces it (a label of
  // the user's, or a test's stand-in for a second commit).
  std::string code_version;
  CpuInfo cpu;  // the CPU kind: results of two kinds differ by about the seed noise (docs/reference.md)
  nlohmann::json to_json() const;
};

Provenance provenance();
// The diff a dirty build was made from (empty for a clean one).
std::string git_diff();
std::string version_line();  // "motionlab 0.1.0 (git abc123, dirty) LibTorch 1.13.0"
// "devices: cpu, cuda (1 GPU); data-parallel: gloo, nccl" (the --version line of what a build trains on).
std::string capabilities_text(int gpus, bool gloo, bool nccl);

}  // namespace motionlab
