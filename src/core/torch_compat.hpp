// Where LibTorch's C++ API differs between Debian's 1.13 and upstream 2.x (the CUDA builds), the one place
// that knows: bfloat16 autocast per device type, and the device a config names.
#pragma once

#include <ATen/autocast_mode.h>
#include <c10/core/impl/DeviceGuardImplInterface.h>
#include <torch/cuda.h>
#include <torch/version.h>

#if TORCH_VERSION_MAJOR > 2 || (TORCH_VERSION_MAJOR == 2 && TORCH_VERSION_MINOR >= 4)
#define MOTIONLAB_TORCH_AUTOCAST_BY_DEVICE 1  // at::autocast::{is,set}_autocast_enabled(device_type, ...)
#else
#define MOTIONLAB_TORCH_AUTOCAST_BY_DEVICE 0  // 1.13: set_cpu_enabled / set_enabled (CUDA)
#endif

namespace motionlab::compat {

inline bool autocast_enabled(c10::DeviceType d) {
#if MOTIONLAB_TORCH_AUTOCAST_BY_DEVICE
  return at::autocast::is_autocast_enabled(d);
#else
  return d == c10::DeviceType::CPU ? at::autocast::is_cpu_enabled() : at::autocast::is_enabled();
#endif
}

inline void set_autocast_enabled(c10::DeviceType d, bool on) {
#if MOTIONLAB_TORCH_AUTOCAST_BY_DEVICE
  at::autocast::set_autocast_enabled(d, on);
#else
  if (d == c10::DeviceType::CPU) at::autocast::set_cpu_enabled(on);
  else at::autocast::set_enabled(on);
#endif
}

inline at::ScalarType autocast_dtype(c10::DeviceType d) {
#if MOTIONLAB_TORCH_AUTOCAST_BY_DEVICE
  return at::autocast::get_autocast_dtype(d);
#else
  return d == c10::DeviceType::CPU ? at::autocast::get_autocast_cpu_dtype() : at::autocast::get_autocast_gpu_dtype();
#endif
}

inline void set_autocast_dtype(c10::DeviceType d, at::ScalarType t) {
#if MOTIONLAB_TORCH_AUTOCAST_BY_DEVICE
  at::autocast::set_autocast_dtype(d, t);
#else
  if (d == c10::DeviceType::CPU) at::autocast::set_autocast_cpu_dtype(t);
  else at::autocast::set_autocast_gpu_dtype(t);
#endif
}

// bfloat16 autocast on one device type for the guard's lifetime; the previous state comes back after
// (also when the guarded code throws), and the cache of cast weights is dropped (stale after a step).
class Bf16Autocast {
 public:
  explicit Bf16Autocast(c10::DeviceType d) : d_(d), was_on_(autocast_enabled(d)), was_type_(autocast_dtype(d)) {
    set_autocast_dtype(d_, at::kBFloat16);
    set_autocast_enabled(d_, true);
  }
  ~Bf16Autocast() {
    set_autocast_enabled(d_, was_on_);
    set_autocast_dtype(d_, was_type_);
    if (!was_on_) at::autocast::clear_cache();
  }
  Bf16Autocast(const Bf16Autocast&) = delete;
  Bf16Autocast& operator=(const Bf16Autocast&) = delete;

 private:
  c10::DeviceType d_;
  bool was_on_;
  at::ScalarType was_type_;
};

// Makes a GPU the process's current device (where LibTorch puts its CUDA context, pinned host memory and
// NCCL's communicator): a data-parallel rank sets its own, else every rank would also open one on GPU 0.
inline void set_current_device(const c10::Device& d) {
  if (d.is_cuda()) c10::impl::getDeviceGuardImpl(d.type())->setDevice(d);
}

// Waits for the device's queued work (timing of GPU phases); nothing on the CPU.
inline void synchronize(const c10::Device& d) {
  if (d.is_cuda()) torch::cuda::synchronize(d.index());
}

}  // namespace motionlab::compat
