// .npy read/write (format 1.0-3.0, little-endian, C order) so Python users can inspect every tensor.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace motionlab {

enum class DType { kFloat32, kFloat64, kInt32, kInt64, kUInt8, kBool };

std::size_t dtype_size(DType t);
const char* dtype_name(DType t);    // "float32", ...
const char* dtype_descr(DType t);   // numpy descr: "<f4", ...

// A dense C-order array as stored in a .npy file. `data` holds the raw little-endian bytes.
struct NpyArray {
  DType dtype = DType::kFloat32;
  std::vector<std::int64_t> shape;
  std::vector<std::uint8_t> data;

  std::int64_t numel() const;
  template <class T>
  const T* as() const { return reinterpret_cast<const T*>(data.data()); }
  template <class T>
  T* as() { return reinterpret_cast<T*>(data.data()); }

  static NpyArray zeros(DType dtype, std::vector<std::int64_t> shape);
  template <class T>
  static NpyArray from(DType dtype, std::vector<std::int64_t> shape, const std::vector<T>& values);
};

std::string shape_string(const std::vector<std::int64_t>& shape);  // "(2, 256, 256)"

// Parses the bytes of a .npy file; `name` is used in error messages (usually the path).
NpyArray parse_npy(std::string_view bytes, const std::string& name);
std::string serialize_npy(const NpyArray& array);

// The largest .npy file read_npy takes (checked against the file size before reading).
constexpr std::uint64_t kMaxNpyBytes = std::uint64_t(4) << 30;
NpyArray read_npy(const std::filesystem::path& path);
// InputError naming `name`, the first NaN or Inf and its index, for a float32 / float64 array; others pass.
void require_finite(const NpyArray& array, const std::string& name);
void write_npy(const std::filesystem::path& path, const NpyArray& array);  // atomic

template <class T>
NpyArray NpyArray::from(DType dtype, std::vector<std::int64_t> shape, const std::vector<T>& values) {
  NpyArray a = zeros(dtype, std::move(shape));
  if (std::size_t(a.numel()) * dtype_size(dtype) != values.size() * sizeof(T))
    throw std::invalid_argument("NpyArray::from: value count does not match the shape");
  std::copy(reinterpret_cast<const std::uint8_t*>(values.data()),
            reinterpret_cast<const std::uint8_t*>(values.data()) + values.size() * sizeof(T), a.data.begin());
  return a;
}

}  // namespace motionlab
