// motionlab: experiment and benchmark harness for weakly/self-supervised LiDAR motion prediction.
#include "cli/cli.hpp"

int main(int argc, char** argv) { return motionlab::cli::run_cli(std::vector<std::string>(argv, argv + argc)); }
