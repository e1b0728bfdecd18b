// The thread budget: how many cores this process may use, split between parallel jobs, intra-op torch
// threads and worker pools. LibTorch defaults to 1 thread here, which is why this is explicit.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <functional>
#include <future>
#include <mutex>
#include <queue>
#include <thread>
#include <vector>

namespace motionlab {

struct ThreadBudget {
  int total = 1;  // cores this process may use

  // The command line's --threads when given (it wins over every config value); else requested > 0: that
  // many; 0: $MOTIONLAB_THREADS if set, else every core of the machine.
  static ThreadBudget resolve(int requested);
  // Records the command line's --threads (0: not given).
  static void set_command_line(int threads);
  // Sets torch's intra-op threads to `total` (and inter-op threads once per process). In thread_torch.cpp.
  void apply_to_torch() const;
};

int hardware_cores();

// A fixed pool of worker threads. Tasks run in submission order; wait via the returned future.
class ThreadPool {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  std::future<void> submit(std::function<void()> task);
  int size() const { return int(workers_.size()); }

 private:
  std::vector<std::thread> workers_;
  std::queue<std::packaged_task<void()>> tasks_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_ = false;
};

// Runs fn(i) for i in [0, n) on up to `threads` threads (the caller's included); rethrows the first error.
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& fn);

}  // namespace motionlab
