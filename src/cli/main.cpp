// motionlab: experiment and benchmark harness for weakly/self-supervised LiDAR motion prediction.
#include <unistd.h>

#include <cstdlib>
#include <cstring>

#include "cli/cli.hpp"

namespace {

// LibTorch's OpenMP threads spin at every barrier by default. When anything else wants the same cores (a
// second job, a compiler, a desktop) the spinning threads starve the ones doing the work: on this 2-core
// machine a training step became 7x slower next to a 2-job compile, and 1.6x slower next to one busy
// process, against no measurable cost of passive waiting when alone. libgomp reads the policy when it is
// loaded, before main, so the commands that compute re-execute themselves once with it set; the user's
// own OMP_WAIT_POLICY is kept.
void passive_openmp(int argc, char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("MOTIONLAB_NO_REEXEC")) return;
  static const char* const kHeavy[] = {"train", "sweep", "demo", "eval", "model", "data", "loss"};
  bool heavy = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) return;
    for (const char* h : kHeavy) heavy = heavy || std::strcmp(argv[i], h) == 0;
  }
  if (!heavy) return;
  ::setenv("OMP_WAIT_POLICY", "PASSIVE", 1);
  ::execv("/proc/self/exe", argv);  // returns only on failure: go on with the default policy
}

}  // namespace

int main(int argc, char** argv) {
  passive_openmp(argc, argv);
  return motionlab::cli::run_cli(std::vector<std::string>(argv, argv + argc));
}
