// Reader of PyTorch checkpoints (torch.save zip archives): a zip directory parser and a restricted pickle
// machine that accepts only tensors and plain containers (dict, OrderedDict, list, tuple, numbers,
// strings). LibTorch 1.13's pickle_load cannot read the OrderedDict that state_dict() returns; this can.
// It is torch-free, so the sanitizer build tests it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/npy.hpp"

namespace motionlab {

struct StoredTensor {
  DType dtype = DType::kFloat32;
  std::vector<std::int64_t> shape, stride;
  std::int64_t offset = 0;  // in elements
  std::shared_ptr<const std::string> storage;

  // The tensor's elements in C order (handles any stride), as an npy-style array.
  NpyArray contiguous() const;
};

struct TorchCheckpoint {
  std::vector<std::pair<std::string, StoredTensor>> state_dict;  // in file order
  std::string found_at;  // "<top level>" or the key that held the state dict, e.g. "model_state_dict"
  std::vector<std::string> other_keys;  // the other top-level keys (epoch, loss, ...)
};

// Reads `path`; InputError naming the file for anything that is not a zip checkpoint of tensors.
TorchCheckpoint read_torch_checkpoint(const std::filesystem::path& path);

// The same from bytes (tests).
TorchCheckpoint parse_torch_checkpoint(const std::string& bytes, const std::string& name);

}  // namespace motionlab
