// motionlab-torch's side of cli/runtime.hpp: the executable with LibTorch, which runs every command.
#include <c10/util/Exception.h>

#include <cstring>

#include "cli/runtime.hpp"
#include "core/log.hpp"
#include "core/process.hpp"
#include "core/strings.hpp"
#include "core/threads.hpp"
#include "train/capabilities.hpp"

namespace motionlab::cli {

// The commands that compute run with passive OpenMP waiting (core/process.hpp says why); the user's own
// OMP_WAIT_POLICY is kept, and so is the one the front end set when it ran this executable.
void before_parse(int argc, char** argv) {
  static const char* const kHeavy[] = {"train", "sweep", "demo", "eval", "model", "data", "loss"};
  bool heavy = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) return;
    for (const char* h : kHeavy) heavy = heavy || std::strcmp(argv[i], h) == 0;
  }
  if (heavy) reexec_with_passive_openmp(argv);
}

std::string devices_line() { return train::capabilities_line(); }

void init_runtime(int threads) {
  forward_torch_warnings();
  // LibTorch defaults to one thread here; every command starts from the explicit budget.
  ThreadBudget::resolve(threads).apply_to_torch();
}

std::string torch_error(const std::exception& e, bool verbose) {
  const auto* t = dynamic_cast<const c10::Error*>(&e);
  if (!t) return "";
  return "libtorch: " + one_line(verbose ? t->what() : t->what_without_backtrace());
}

}  // namespace motionlab::cli
