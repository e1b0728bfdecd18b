// motionlab: experiment and benchmark harness for weakly/self-supervised LiDAR motion prediction. The same
// main for both executables: `motionlab` (torch-free, runtime_front.cpp) and motionlab-torch.
#include "cli/cli.hpp"
#include "cli/runtime.hpp"

int main(int argc, char** argv) {
  motionlab::cli::before_parse(argc, argv);
  return motionlab::cli::run_cli(std::vector<std::string>(argv, argv + argc));
}
