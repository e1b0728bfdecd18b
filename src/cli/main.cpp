// motionlab: experiment and benchmark harness for weakly/self-supervised LiDAR motion prediction.
#include <unistd.h>

#include <cstdlib>
#include <cstring>

#include "cli/cli.hpp"
#include "core/process.hpp"

namespace {

// The commands that compute run with passive OpenMP waiting (core/process.hpp says why); the user's own
// OMP_WAIT_POLICY is kept.
void passive_openmp(int argc, char** argv) {
  static const char* const kHeavy[] = {"train", "sweep", "demo", "eval", "model", "data", "loss"};
  bool heavy = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) return;
    for (const char* h : kHeavy) heavy = heavy || std::strcmp(argv[i], h) == 0;
  }
  if (heavy) motionlab::reexec_with_passive_openmp(argv);
}

}  // namespace

int main(int argc, char** argv) {
  passive_openmp(argc, argv);
  return motionlab::cli::run_cli(std::vector<std::string>(argv, argv + argc));
}
