#include "core/process.hpp"

#include <malloc.h>

namespace motionlab {

void tune_allocator() {
  static bool done = false;
  if (done) return;
  done = true;
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // blocks below 256 MiB come from the heap
  mallopt(M_TRIM_THRESHOLD, 512 << 20);  // and up to 512 MiB of free heap is kept
  mallopt(M_TOP_PAD, 16 << 20);
}

}  // namespace motionlab
