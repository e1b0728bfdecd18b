// Process-wide settings every entry point applies first (the CLI, benchmarks).
#pragma once

namespace motionlab {

// Keeps freed memory in the heap instead of returning every large block to the kernel: LibTorch frees and
// reallocates the same grid-sized buffers at every step, and each fresh mmap costs page faults (measured:
// 15% of the RCCD loss time went to the kernel before this).
void tune_allocator();

// In a forked child before exec: stdout and stderr into `log` (appended or truncated), stdin from
// /dev/null. Async-signal-safe calls only.
void redirect_child_stdio(const char* log, bool append);

}  // namespace motionlab
