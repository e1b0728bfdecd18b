#include "core/threads.hpp"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <exception>
#include <mutex>
#include <string>
#include <system_error>
#include <thread>
#include <vector>

#include "core/error.hpp"

namespace motionlab {

int hardware_cores() {
  const unsigned n = std::thread::hardware_concurrency();
  return n ? int(n) : 1;
}

namespace {
int g_command_line_threads = 0;
}

void ThreadBudget::set_command_line(int threads) { g_command_line_threads = threads; }

ThreadBudget ThreadBudget::resolve(int requested) {
  if (requested < 0 || requested > kMaxThreads)
    throw InputError("threads: expected a number in [0, " + std::to_string(kMaxThreads) + "], got " + std::to_string(requested));
  ThreadBudget b;
  if (g_command_line_threads > 0) {
    b.total = g_command_line_threads;  // the user's --threads wins over every config value
  } else if (requested > 0) {
    b.total = requested;
  } else if (const char* env = std::getenv("MOTIONLAB_THREADS"); env && *env) {
    char* end = nullptr;
    const long v = std::strtol(env, &end, 10);
    if (*end || v < 1 || v > kMaxThreads)
      throw InputError(std::string("MOTIONLAB_THREADS: expected a positive integer, got '") + env + "'");
    b.total = int(v);
  } else {
    b.total = hardware_cores();
  }
  return b;
}

void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& fn) {
  const int t = std::max(1, std::min<int>(threads, int(std::min<std::size_t>(n, 1 << 20))));
  if (t <= 1 || n <= 1) {
    for (std::size_t i = 0; i < n; ++i) fn(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex err_mu;
  auto work = [&] {
    while (true) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) return;
      try {
        fn(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(err_mu);
        if (!error) error = std::current_exception();
        next = n;  // stop handing out work
      }
    }
  };
  std::vector<std::thread> pool;
  // A thread the system refuses (a limit on processes) leaves the work to those that started: never
  // std::terminate with threads unjoined (`data ground --threads 100000` once aborted).
  for (int k = 1; k < t; ++k) {
    try {
      pool.emplace_back(work);
    } catch (const std::system_error&) {
      break;
    }
  }
  work();
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace motionlab
