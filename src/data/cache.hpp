// The sample cache's file format: one file per sample, "MLCACHE1" magic, a format version, a JSON header
// (the data config hash, free metadata, and per array its name, dtype, shape, offset and size), 64-byte
// aligned array blocks, and a SHA-256 trailer over everything before it. Files are written atomically and
// read through mmap, so arrays are views into the page cache rather than copies.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace motionlab::data {

constexpr std::uint32_t kCacheFormatVersion = 1;
// The largest cache entry a reader maps (a paper-grid sample is about 10 MB).
constexpr std::uint64_t kMaxCacheEntryBytes = std::uint64_t(1) << 31;

enum class CacheDType : std::uint8_t { kU8 = 1, kI16, kU16, kI32, kU32, kF32, kF64, kI64 };
std::size_t dtype_size(CacheDType t);
const char* dtype_name(CacheDType t);

template <class T>
constexpr CacheDType cache_dtype();
template <> constexpr CacheDType cache_dtype<std::uint8_t>() { return CacheDType::kU8; }
template <> constexpr CacheDType cache_dtype<std::int16_t>() { return CacheDType::kI16; }
template <> constexpr CacheDType cache_dtype<std::uint16_t>() { return CacheDType::kU16; }
template <> constexpr CacheDType cache_dtype<std::int32_t>() { return CacheDType::kI32; }
template <> constexpr CacheDType cache_dtype<std::uint32_t>() { return CacheDType::kU32; }
template <> constexpr CacheDType cache_dtype<float>() { return CacheDType::kF32; }
template <> constexpr CacheDType cache_dtype<double>() { return CacheDType::kF64; }
template <> constexpr CacheDType cache_dtype<std::int64_t>() { return CacheDType::kI64; }

class CacheWriter {
 public:
  template <class T>
  void add(const std::string& name, const std::vector<T>& values, std::vector<std::int64_t> shape) {
    add_raw(name, cache_dtype<T>(), std::move(shape), values.data(), values.size() * sizeof(T));
  }
  void add_raw(const std::string& name, CacheDType dtype, std::vector<std::int64_t> shape, const void* data,
               std::size_t bytes);
  // Writes atomically (temp file + fsync + rename).
  void write(const std::filesystem::path& path, const std::string& config_hash, const nlohmann::json& meta) const;

 private:
  struct Entry {
    std::string name;
    CacheDType dtype;
    std::vector<std::int64_t> shape;
    std::vector<std::uint8_t> bytes;
  };
  std::vector<Entry> entries_;
};

template <class T>
struct ArrayView {
  const T* data = nullptr;
  std::vector<std::int64_t> shape;
  std::size_t size() const {
    std::size_t n = 1;
    for (auto d : shape) n *= std::size_t(d);
    return n;
  }
  const T& operator[](std::size_t i) const { return data[i]; }
};

class CacheFile {
 public:
  // InputError naming the file for a bad magic, an unknown version, a truncated file, a checksum mismatch
  // (verify = true), or a header that does not parse. expected_hash non-empty: also a hash mismatch.
  static CacheFile open(const std::filesystem::path& path, const std::string& expected_hash, bool verify);
  CacheFile() = default;
  CacheFile(CacheFile&&) noexcept;
  CacheFile& operator=(CacheFile&&) noexcept;
  CacheFile(const CacheFile&) = delete;
  CacheFile& operator=(const CacheFile&) = delete;
  ~CacheFile();

  const std::string& config_hash() const { return hash_; }
  const nlohmann::json& meta() const { return meta_; }
  bool has(const std::string& name) const { return arrays_.count(name) > 0; }
  template <class T>
  ArrayView<T> view(const std::string& name) const {
    const Array& a = find(name, cache_dtype<T>());
    return {reinterpret_cast<const T*>(base_ + a.offset), a.shape};
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  struct Array {
    CacheDType dtype;
    std::vector<std::int64_t> shape;
    std::size_t offset, bytes;
  };
  const Array& find(const std::string& name, CacheDType dtype) const;
  std::filesystem::path path_;
  const std::uint8_t* base_ = nullptr;
  std::size_t size_ = 0;
  std::string hash_;
  nlohmann::json meta_;
  std::map<std::string, Array> arrays_;
};

// The hash stored in a cache file's header without mapping or verifying it ("" when unreadable).
std::string peek_cache_hash(const std::filesystem::path& path);

}  // namespace motionlab::data
