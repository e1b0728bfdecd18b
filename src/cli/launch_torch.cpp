#include "cli/launch.hpp"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <iostream>
#include <thread>

#include "core/error.hpp"
#include "core/signals.hpp"
#include "train/distributed.hpp"

namespace motionlab::cli {

int launch_ranks(int nproc, const std::vector<std::string>& args, int grace_s) {
  const int port = train::dist::free_local_port();
  const pid_t parent = ::getpid();
  std::vector<pid_t> pids(std::size_t(nproc), -1);
  for (int r = 0; r < nproc; ++r) {
    const pid_t pid = ::fork();
    if (pid < 0) {
      for (pid_t p : pids)
        if (p > 0) ::kill(p, SIGKILL);
      throw RuntimeFailure("train --nproc: fork failed");
    }
    if (pid == 0) {
      ::prctl(PR_SET_PDEATHSIG, SIGKILL);
      if (::getppid() != parent) _exit(127);
      ::setenv("RANK", std::to_string(r).c_str(), 1);
      ::setenv("LOCAL_RANK", std::to_string(r).c_str(), 1);
      ::setenv("WORLD_SIZE", std::to_string(nproc).c_str(), 1);
      ::setenv("LOCAL_WORLD_SIZE", std::to_string(nproc).c_str(), 1);
      ::setenv("MASTER_ADDR", "127.0.0.1", 1);
      ::setenv("MASTER_PORT", std::to_string(port).c_str(), 1);
      ::setenv("MOTIONLAB_LAUNCHED", "1", 1);
      std::vector<char*> argv;
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      ::execv(argv[0], argv.data());
      _exit(127);
    }
    pids[std::size_t(r)] = pid;
  }
  // Wait for all; after the first failure the rest get grace_s seconds.
  int alive = nproc, first_code = 0;
  std::chrono::steady_clock::time_point deadline{};
  bool failing = false, forwarded = false;
  while (alive > 0) {
    int st = 0;
    // Polled: a stop request (SIGTERM / SIGINT to this launcher) is passed on to the ranks, which stop at
    // their next batch; those that do not end within grace_s are killed like after a failure.
    const pid_t pid = ::waitpid(-1, &st, WNOHANG);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    if (pid == 0 && !failing) {
      if (stop_requested() && !forwarded) {
        forwarded = true;
        for (int r = 0; r < nproc; ++r)
          if (pids[std::size_t(r)] > 0) ::kill(pids[std::size_t(r)], stop_signal());
        failing = true;
        first_code = 128 + stop_signal();
        deadline = std::chrono::steady_clock::now() + std::chrono::seconds(grace_s);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    if (pid == 0) {  // failing: nothing ended yet
      if (std::chrono::steady_clock::now() > deadline) {
        for (int r = 0; r < nproc; ++r) {
          if (pids[std::size_t(r)] <= 0) continue;
          std::cerr << "error: rank " << r << " of " << nproc << " did not stop within " << grace_s
                    << " s of the failure; killed\n";
          ::kill(pids[std::size_t(r)], SIGKILL);
        }
        deadline = std::chrono::steady_clock::now() + std::chrono::hours(1);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    int rank = -1;
    for (int r = 0; r < nproc; ++r)
      if (pids[std::size_t(r)] == pid) rank = r;
    if (rank < 0) continue;
    pids[std::size_t(rank)] = -1;
    --alive;
    const bool ok = WIFEXITED(st) && WEXITSTATUS(st) == 0;
    if (ok) continue;
    const int code = WIFEXITED(st) ? WEXITSTATUS(st) : int(ExitCode::kRuntime);
    if (!failing) {
      failing = true;
      first_code = code;
      deadline = std::chrono::steady_clock::now() + std::chrono::seconds(grace_s);
      if (WIFSIGNALED(st)) {
        std::cerr << "error: train --nproc " << nproc << ": rank " << rank << " was killed by signal " << WTERMSIG(st)
                  << " (" << strsignal(WTERMSIG(st)) << ")" << (alive > 0 ? "; stopping the other ranks" : "") << "\n";
      } else if (WEXITSTATUS(st) == 127) {
        std::cerr << "error: train --nproc " << nproc << ": rank " << rank << " could not start " << args[0] << "\n";
      }
      // A rank that exited with an error has said why itself.
    }
  }
  return first_code;
}

}  // namespace motionlab::cli
