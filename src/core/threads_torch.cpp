#include <ATen/Parallel.h>

#include <mutex>

#include "core/threads.hpp"

namespace motionlab {

void ThreadBudget::apply_to_torch() const {
  at::set_num_threads(total);
  // Inter-op threads can be set only once, before any inter-op work; two is enough for our use.
  static std::once_flag once;
  std::call_once(once, [] {
    try {
      at::set_num_interop_threads(2);
    } catch (const std::exception&) {
      // already started by an earlier torch call: keep its value
    }
  });
}

}  // namespace motionlab
