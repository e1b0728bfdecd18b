// Conversions between .npy arrays and torch tensors (CPU, contiguous, same dtype).
#pragma once

#include <torch/types.h>

#include <filesystem>

#include "core/npy.hpp"

namespace motionlab {

torch::Tensor to_tensor(const NpyArray& array);      // copies
NpyArray from_tensor(const torch::Tensor& tensor);   // copies; float16/bfloat16 are written as float32

torch::Tensor read_npy_tensor(const std::filesystem::path& path);
void write_npy_tensor(const std::filesystem::path& path, const torch::Tensor& tensor);

}  // namespace motionlab
