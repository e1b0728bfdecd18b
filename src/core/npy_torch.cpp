#include "core/npy_torch.hpp"

#include <cstring>

#include "core/error.hpp"

namespace motionlab {

namespace {
torch::ScalarType scalar_type(DType t) {
  switch (t) {
    case DType::kFloat32: return torch::kFloat32;
    case DType::kFloat64: return torch::kFloat64;
    case DType::kInt32: return torch::kInt32;
    case DType::kInt64: return torch::kInt64;
    case DType::kUInt8: return torch::kUInt8;
    case DType::kBool: return torch::kBool;
  }
  return torch::kFloat32;
}
}  // namespace

torch::Tensor to_tensor(const NpyArray& a) {
  torch::Tensor t = torch::empty(a.shape, torch::TensorOptions().dtype(scalar_type(a.dtype)));
  if (!a.data.empty()) std::memcpy(t.data_ptr(), a.data.data(), a.data.size());
  return t;
}

NpyArray from_tensor(const torch::Tensor& tensor) {
  torch::Tensor t = tensor.detach().to(torch::kCPU);
  DType d;
  switch (t.scalar_type()) {
    case torch::kFloat32: d = DType::kFloat32; break;
    case torch::kFloat64: d = DType::kFloat64; break;
    case torch::kInt32: d = DType::kInt32; break;
    case torch::kInt64: d = DType::kInt64; break;
    case torch::kUInt8: d = DType::kUInt8; break;
    case torch::kBool: d = DType::kBool; break;
    case torch::kHalf:
    case torch::kBFloat16:
      t = t.to(torch::kFloat32);
      d = DType::kFloat32;
      break;
    default:
      throw RuntimeFailure(std::string("cannot write a tensor of dtype ") + c10::toString(t.scalar_type()) +
                           " as .npy");
  }
  t = t.contiguous();
  NpyArray a = NpyArray::zeros(d, t.sizes().vec());
  if (!a.data.empty()) std::memcpy(a.data.data(), t.data_ptr(), a.data.size());
  return a;
}

torch::Tensor read_npy_tensor(const std::filesystem::path& path) { return to_tensor(read_npy(path)); }

void write_npy_tensor(const std::filesystem::path& path, const torch::Tensor& tensor) {
  write_npy(path, from_tensor(tensor));
}

}  // namespace motionlab
