// Process-wide settings every entry point applies first (the CLI, benchmarks).
#pragma once

namespace motionlab {

// Keeps freed memory in the heap instead of returning every large block to the kernel: LibTorch frees and
// reallocates the same grid-sized buffers at every step, and each fresh mmap costs page faults (measured:
// 15% of the RCCD loss time went to the kernel before this).
void tune_allocator();

// LibTorch's OpenMP threads spin at every barrier by default. When anything else wants the same cores (a
// second job, a compiler, a desktop) the spinning threads starve the ones doing the work: on a 2-core
// machine a training step became 7x slower next to a 2-job compile, and the RCCD loss at 12k points up to
// 9x slower beside a sweep and a build (issue 39), against no measurable cost of passive waiting when alone.
// libgomp reads the policy when it is loaded, before main, so a computing process re-executes itself once
// with OMP_WAIT_POLICY=PASSIVE (returns at once when the policy is set already, or MOTIONLAB_NO_REEXEC is;
// returns only on a failed exec otherwise). The CLI's computing commands and every benchmark binary call it.
void reexec_with_passive_openmp(char** argv);

// In a forked child before exec: stdout and stderr into `log` (appended or truncated), stdin from
// /dev/null. Async-signal-safe calls only.
void redirect_child_stdio(const char* log, bool append);

}  // namespace motionlab
