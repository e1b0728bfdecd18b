#include "support/testing.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include "data/synth/synth.hpp"

#include <fcntl.h>
#include <poll.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <random>
#include <stdexcept>

#include "core/error.hpp"
#include "core/strings.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace motionlab::test {

std::vector<std::string> ProcessResult::err_lines() const {
  std::vector<std::string> lines;
  for (auto& l : split(err, '\n'))
    if (!l.empty()) lines.push_back(l);
  return lines;
}

ProcessResult run_process(const std::vector<std::string>& argv, const fs::path& cwd) {
  int out_pipe[2], err_pipe[2];
  if (pipe(out_pipe) != 0 || pipe(err_pipe) != 0) throw std::runtime_error("pipe failed");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, out_pipe[1], 1);
  posix_spawn_file_actions_adddup2(&fa, err_pipe[1], 2);
  posix_spawn_file_actions_addclose(&fa, out_pipe[0]);
  posix_spawn_file_actions_addclose(&fa, err_pipe[0]);
  std::vector<std::string> args = argv;
  std::string shell_cmd;
  if (!cwd.empty()) {
    // posix_spawn has no portable chdir action in glibc 2.36; go through a tiny shell wrapper.
    std::vector<std::string> wrapped = {"/bin/sh", "-c", "cd \"$0\" && exec \"$@\"", cwd.string()};
    wrapped.insert(wrapped.end(), args.begin(), args.end());
    args = wrapped;
  }
  std::vector<char*> cargv;
  for (auto& a : args) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  pid_t pid;
  const int rc = posix_spawnp(&pid, cargv[0], &fa, nullptr, cargv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  close(out_pipe[1]);
  close(err_pipe[1]);
  if (rc != 0) throw std::runtime_error("posix_spawn failed for " + argv[0]);
  ProcessResult r;
  pollfd fds[2] = {{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}};
  int open_count = 2;
  char buf[65536];
  while (open_count > 0) {
    if (poll(fds, 2, -1) < 0) break;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t n = read(fds[i].fd, buf, sizeof buf);
      if (n <= 0) {
        close(fds[i].fd);
        fds[i].fd = -1;
        --open_count;
      } else {
        (i == 0 ? r.out : r.err).append(buf, std::size_t(n));
      }
    }
  }
  int status = 0;
  waitpid(pid, &status, 0);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

ProcessResult run_motionlab(const std::vector<std::string>& args, const fs::path& cwd) {
  std::vector<std::string> argv = {MOTIONLAB_BIN};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_process(argv, cwd);
}

TempDir::TempDir() {
  std::random_device rd;
  path_ = fs::temp_directory_path() / ("motionlab_test_" + std::to_string(::getpid()) + "_" + std::to_string(rd()));
  fs::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

void TempDir::write(const std::string& name, const std::string& content) const {
  const fs::path p = path_ / name;
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << content;
}

std::vector<std::string> TempDir::listing() const {
  std::vector<std::string> out;
  for (auto& e : fs::recursive_directory_iterator(path_)) out.push_back(fs::relative(e.path(), path_).string());
  std::sort(out.begin(), out.end());
  return out;
}

std::string input_error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}

int spawn_motionlab(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> argv_s{MOTIONLAB_BIN};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    ::dup2(fd, 1);
    ::dup2(fd, 2);
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    _exit(127);
  }
  return int(pid);
}

int wait_process(int pid) {
  int st = 0;
  ::waitpid(pid_t(pid), &st, 0);
  if (WIFEXITED(st)) return WEXITSTATUS(st);
  if (WIFSIGNALED(st)) return -WTERMSIG(st);
  return -1;
}

ProcessResult prepare_tiny_cache(const fs::path& cache_dir) {
  return run_motionlab({"data", "prepare", "--profile", "tiny", "--dataset", synth_fixture().string(),
                        "runtime.cache_dir=" + cache_dir.string()});
}

fs::path synth_fixture(const std::string& profile, std::uint64_t seed) {
  // Built once per test build (tests run as separate processes): under the build tree, guarded by a lock
  // file, and rebuilt when older than the running test executable (a changed generator).
  const fs::path exe = fs::read_symlink("/proc/self/exe");
  const fs::path dir = fs::path(MOTIONLAB_FIXTURE_DIR);
  fs::create_directories(dir);
  const fs::path root = dir / ("synth-" + profile + "-" + std::to_string(seed));
  const int fd = ::open((dir / ("synth-" + profile + ".lock")).c_str(), O_CREAT | O_RDWR, 0644);
  ::flock(fd, LOCK_EX);
  std::error_code ec;
  const bool fresh = fs::exists(root / "synth.json") && fs::last_write_time(root / "synth.json", ec) > fs::last_write_time(exe, ec);
  if (!fresh) {
    data::synth::SynthOptions o;
    o.out = root;
    o.profile = profile;
    o.seed = seed;
    o.overwrite = true;
    o.progress = false;
    o.threads = 2;
    data::synth::generate_dataset(o);
  }
  ::flock(fd, LOCK_UN);
  ::close(fd);
  return root;
}

fs::path test_data_dir() { return MOTIONLAB_TEST_DATA; }
fs::path unpacked_test_data_dir() { return MOTIONLAB_TEST_DATA_UNPACKED; }
fs::path source_dir() { return MOTIONLAB_SOURCE_DIR; }

fs::path data_path(const std::string& rel) {
  const fs::path in_tree = test_data_dir() / rel;
  if (fs::exists(in_tree)) return in_tree;
  const fs::path unpacked = unpacked_test_data_dir() / rel;
  if (fs::exists(unpacked)) return unpacked;
  throw std::runtime_error("test data '" + rel + "' is neither in " + test_data_dir().string() + " nor in " +
                           unpacked_test_data_dir().string() + " (rerun cmake to unpack the archives)");
}

int dead_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) _exit(0);
  int st = 0;
  ::waitpid(pid, &st, 0);
  return int(pid);
}

}  // namespace motionlab::test
