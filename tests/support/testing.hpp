// Test helpers: running the motionlab binary as a user would, temporary folders, fixture paths.
#pragma once

#include <filesystem>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace motionlab::test {

struct ProcessResult {
  int exit_code = -1;
  std::string out, err;
  std::vector<std::string> err_lines() const;
};

// Runs `argv` (argv[0] is the program) with no stdin; captures stdout and stderr.
ProcessResult run_process(const std::vector<std::string>& argv, const std::filesystem::path& cwd = {});
// Runs the motionlab executable built next to the tests.
ProcessResult run_motionlab(const std::vector<std::string>& args, const std::filesystem::path& cwd = {});

// Starts the motionlab executable in the background (output to `log`); returns its pid.
int spawn_motionlab(const std::vector<std::string>& args, const std::filesystem::path& log);
// Waits for a spawned process; returns its exit code, or -signal.
int wait_process(int pid);

// A pid that names no process: a child that has exited and been reaped (a "killed writer" for the clean-up tests).
int dead_pid();

// A fresh directory removed at scope exit.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }
  void write(const std::string& name, const std::string& content) const;
  // Every file below the folder, relative, sorted (to assert that nothing was written).
  std::vector<std::string> listing() const;

 private:
  std::filesystem::path path_;
};

// The message of the InputError that `f` throws, or "<no error>".
std::string input_error_of(const std::function<void()>& f);

// A synthetic dataset generated once per test build and shared by the test processes (read-only use).
std::filesystem::path synth_fixture(const std::string& profile = "tiny", std::uint64_t seed = 7);

// `data prepare --profile tiny` of the synthetic fixture into `cache_dir` (runtime.cache_dir).
ProcessResult prepare_tiny_cache(const std::filesystem::path& cache_dir);

// tests/data in the source tree, and <build>/test-data where CMake unpacks its archives.
std::filesystem::path test_data_dir();
std::filesystem::path unpacked_test_data_dir();
// The repository root (experiments/, sweeps/, README.md); tests only, the program never reads it.
std::filesystem::path source_dir();
// A file or folder of the test data, e.g. data_path("golden/reference-seed0"), data_path("real/README.md"):
// found in tests/data, else in the unpacked archives; throws when in neither.
std::filesystem::path data_path(const std::string& rel);

}  // namespace motionlab::test
