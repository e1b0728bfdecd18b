// Start-up cost of the commands that need no tensors: the CPU time (user + system, from wait4's rusage) and
// the wall time of one `motionlab ...` process, against the same command in motionlab-torch (what every
// command cost before the torch-free front end: LibTorch's 290 libraries loaded and initialised).
// Run: build/release/tests/bench_cli   (counters: cpu_ms per command)
#include <benchmark/benchmark.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "calibration.hpp"

namespace {

const std::string kFront = MOTIONLAB_BIN;
const std::string kTorch = (std::filesystem::path(MOTIONLAB_BIN).parent_path() / "motionlab-torch").string();
const std::string kSource = MOTIONLAB_SOURCE_DIR;

// One run of argv with stdout and stderr to /dev/null; returns its CPU seconds, or -1 on failure.
double run_once(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open("/dev/null", O_RDWR);
    ::dup2(fd, 0);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  rusage ru{};
  if (::wait4(pid, &status, 0, &ru) != pid || !WIFEXITED(status) || WEXITSTATUS(status) != 0) return -1;
  auto s = [](const timeval& t) { return double(t.tv_sec) + 1e-6 * double(t.tv_usec); };
  return s(ru.ru_utime) + s(ru.ru_stime);
}

void run_command(benchmark::State& state, const std::string& exe, std::vector<std::string> args) {
  args.insert(args.begin(), exe);
  double cpu = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c = run_once(args);
    state.SetIterationTime(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (c < 0) {
      state.SkipWithError(("failed: " + args[0] + " " + args[1]).c_str());
      return;
    }
    cpu += c;
  }
  state.counters["cpu_ms"] = benchmark::Counter(1e3 * cpu / double(state.iterations()));
}

const std::vector<std::pair<std::string, std::vector<std::string>>>& commands() {
  static const std::vector<std::pair<std::string, std::vector<std::string>>> c{
      {"list", {"list"}},
      {"version", {"--version"}},
      {"help", {"--help"}},
      {"train_help", {"train", "--help"}},
      {"config_show", {"config", "show", kSource + "/experiments/cpu/weakmotion_fb.yaml"}},
      {"sweep_plan", {"sweep", "plan", kSource + "/sweeps/cpu/table6.yaml", "--db", "/nonexistent/plan.sqlite"}},
  };
  return c;
}

}  // namespace


int main(int argc, char** argv) {
  for (const auto& [name, args] : commands()) {
    benchmark::RegisterBenchmark(("BM_Start/motionlab/" + name).c_str(), [args = args](benchmark::State& s) { run_command(s, kFront, args); })
        ->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(0.5);
    benchmark::RegisterBenchmark(("BM_Start/motionlab-torch/" + name).c_str(), [args = args](benchmark::State& s) { run_command(s, kTorch, args); })
        ->UseManualTime()->Unit(benchmark::kMillisecond)->MinTime(0.5);
  }
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
