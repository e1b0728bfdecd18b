// The torch-free `motionlab`'s side of cli/runtime.hpp and cli/torch_commands.hpp. This executable does not
// load LibTorch (about 290 shared libraries and their static initialisers: 0.4-1.3 CPU-s before a first
// line), so `list`, `config`, `sweep plan|status|run`, `report`, `results`, `data ...` and `--help` answer
// at once. A command that needs torch is parsed here like any other (so its errors and --help are the
// same) and then runs in motionlab-torch, which sits beside this executable, by exec: the same process id,
// stdio, signals and exit code, the way it ran before the split.
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>

#include "cli/cli.hpp"
#include "cli/runtime.hpp"
#include "cli/torch_commands.hpp"
#include "core/error.hpp"
#include "core/provenance.hpp"

#ifndef MOTIONLAB_BUILD_CUDA
#define MOTIONLAB_BUILD_CUDA 0
#endif
#ifndef MOTIONLAB_BUILD_GLOO
#define MOTIONLAB_BUILD_GLOO 0
#endif
#ifndef MOTIONLAB_BUILD_NCCL
#define MOTIONLAB_BUILD_NCCL 0
#endif

namespace fs = std::filesystem;

namespace motionlab::cli {

namespace {

// Runs this command line in motionlab-torch; returns only by throwing.
[[noreturn]] void exec_torch() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (ec) throw RuntimeFailure("cannot find this executable (/proc/self/exe: " + ec.message() + ")");
  const fs::path torch = self.parent_path() / "motionlab-torch";
  if (::access(torch.c_str(), X_OK) != 0)
    throw RuntimeFailure("this command needs LibTorch: " + torch.string() + " (installed beside " + self.filename().string() +
                         ") is missing or not executable (" + std::strerror(errno) + ")");
  const auto& args = command_line();
  std::vector<std::string> copy(args.begin(), args.end());
  copy[0] = torch.string();
  std::vector<char*> argv;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  // Every torch command computes: libgomp reads its wait policy when it loads, so it is set here, once,
  // rather than by motionlab-torch re-executing itself (core/process.hpp). A user's own policy is kept.
  if (!std::getenv("OMP_WAIT_POLICY") && !std::getenv("MOTIONLAB_NO_REEXEC")) ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  std::cout.flush();
  std::fflush(nullptr);
  ::execv(argv[0], argv.data());
  throw RuntimeFailure("cannot run " + torch.string() + ": " + std::strerror(errno));
}

}  // namespace

void before_parse(int, char**) {}

std::string devices_line() {
  // A LibTorch with CUDA: the GPUs this process sees are counted by motionlab-torch.
  if (MOTIONLAB_BUILD_CUDA) exec_torch();
  return capabilities_text(0, MOTIONLAB_BUILD_GLOO, MOTIONLAB_BUILD_NCCL);
}

void init_runtime(int) {}

std::string torch_error(const std::exception&, bool) { return ""; }

int run_train(const TrainCmdOptions&) { exec_torch(); }
int run_eval_run(const EvalRunOptions&) { exec_torch(); }
int run_loss_eval(const LossEvalOptions&) { exec_torch(); }
int run_model_summary(const ModelSummaryOptions&) { exec_torch(); }
int run_model_import(const ModelImportOptions&) { exec_torch(); }
int run_model_run(const ModelRunOptions&) { exec_torch(); }

}  // namespace motionlab::cli
