// The thread budget: how many cores this process may use, split between parallel jobs, intra-op torch
// threads and the parallel_for workers. LibTorch defaults to 1 thread here, which is why this is explicit.
#pragma once

#include <cstddef>
#include <functional>

namespace motionlab {

// The most threads any option may ask for (--threads, runtime.threads, $MOTIONLAB_THREADS).
constexpr int kMaxThreads = 4096;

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

// Runs fn(i) for i in [0, n) on up to `threads` threads (the caller's included); rethrows the first error.
void parallel_for(std::size_t n, int threads, const std::function<void(std::size_t)>& fn);

}  // namespace motionlab
