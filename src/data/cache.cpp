#include "data/cache.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstring>
#include <fstream>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/sha256.hpp"

namespace fs = std::filesystem;

namespace motionlab::data {

namespace {
constexpr char kMagic[8] = {'M', 'L', 'C', 'A', 'C', 'H', 'E', '1'};
constexpr std::size_t kAlign = 64;
std::size_t align_up(std::size_t x) { return (x + kAlign - 1) / kAlign * kAlign; }
}  // namespace

std::size_t dtype_size(CacheDType t) {
  switch (t) {
    case CacheDType::kU8: return 1;
    case CacheDType::kI16:
    case CacheDType::kU16: return 2;
    case CacheDType::kI32:
    case CacheDType::kU32:
    case CacheDType::kF32: return 4;
    case CacheDType::kF64:
    case CacheDType::kI64: return 8;
  }
  return 0;
}

const char* dtype_name(CacheDType t) {
  switch (t) {
    case CacheDType::kU8: return "u8";
    case CacheDType::kI16: return "i16";
    case CacheDType::kU16: return "u16";
    case CacheDType::kI32: return "i32";
    case CacheDType::kU32: return "u32";
    case CacheDType::kF32: return "f32";
    case CacheDType::kF64: return "f64";
    case CacheDType::kI64: return "i64";
  }
  return "?";
}

void CacheWriter::add_raw(const std::string& name, CacheDType dtype, std::vector<std::int64_t> shape, const void* data,
                          std::size_t bytes) {
  std::size_t n = 1;
  for (auto d : shape) n *= std::size_t(d);
  if (n * dtype_size(dtype) != bytes) throw std::logic_error("cache array '" + name + "': shape does not match its size");
  Entry e{name, dtype, std::move(shape), {}};
  e.bytes.assign(static_cast<const std::uint8_t*>(data), static_cast<const std::uint8_t*>(data) + bytes);
  entries_.push_back(std::move(e));
}

void CacheWriter::write(const fs::path& path, const std::string& config_hash, const nlohmann::json& meta) const {
  // Offsets are relative to the first data byte; the header is written first, so compute them up front.
  nlohmann::json arrays = nlohmann::json::array();
  std::size_t off = 0;
  for (const auto& e : entries_) {
    arrays.push_back({{"name", e.name}, {"dtype", dtype_name(e.dtype)}, {"code", int(e.dtype)}, {"shape", e.shape},
                      {"offset", off}, {"bytes", e.bytes.size()}});
    off = align_up(off + e.bytes.size());
  }
  const std::string header = nlohmann::json{{"config_hash", config_hash}, {"meta", meta}, {"arrays", arrays}}.dump();
  std::string out(kMagic, 8);
  auto put32 = [&](std::uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
  put32(kCacheFormatVersion);
  put32(std::uint32_t(header.size()));
  out += header;
  out.resize(align_up(out.size()), '\0');
  const std::size_t data0 = out.size();
  for (const auto& e : entries_) {
    out.append(reinterpret_cast<const char*>(e.bytes.data()), e.bytes.size());
    out.resize(data0 + align_up(out.size() - data0), '\0');
  }
  Sha256 h;
  h.update(out.data(), out.size());
  const auto digest = h.digest();
  out.append(reinterpret_cast<const char*>(digest.data()), digest.size());

  // A fresh temp name opened with O_EXCL | O_NOFOLLOW, renamed into place: a link planted at a predictable
  // name is never followed, and the temp file of a killed writer is removed by the next prepare.
  write_file_atomic(path, out);
}

CacheFile::CacheFile(CacheFile&& o) noexcept { *this = std::move(o); }
CacheFile& CacheFile::operator=(CacheFile&& o) noexcept {
  if (this != &o) {
    if (base_) ::munmap(const_cast<std::uint8_t*>(base_), size_);
    path_ = std::move(o.path_);
    base_ = o.base_, size_ = o.size_;
    hash_ = std::move(o.hash_), meta_ = std::move(o.meta_), arrays_ = std::move(o.arrays_);
    o.base_ = nullptr, o.size_ = 0;
  }
  return *this;
}
CacheFile::~CacheFile() {
  if (base_) ::munmap(const_cast<std::uint8_t*>(base_), size_);
}

CacheFile CacheFile::open(const fs::path& path, const std::string& expected_hash, bool verify) {
  auto fail = [&](const std::string& what) -> CacheFile {
    throw InputError(path.string() + ": " + what + " (motionlab data prepare rebuilds it)");
  };
  // A FIFO, a device or a folder at an entry's name is refused without blocking (open_regular_file).
  OpenFile of;
  try {
    of = open_regular_file(path, kMaxCacheEntryBytes);
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) + " (a cache entry; motionlab data prepare rebuilds it)");
  }
  const int fd = of.fd;
  const std::size_t size = std::size_t(of.size);
  if (size < 16 + 32) {
    ::close(fd);
    fail("truncated cache entry (" + std::to_string(size) + " bytes)");
  }
  void* m = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  ::close(fd);
  if (m == MAP_FAILED) fail("cannot map the cache entry");
  CacheFile f;
  f.path_ = path;
  f.base_ = static_cast<const std::uint8_t*>(m);
  f.size_ = size;
  if (std::memcmp(f.base_, kMagic, 8) != 0) fail("not a motionlab cache entry (bad magic)");
  std::uint32_t version, hlen;
  std::memcpy(&version, f.base_ + 8, 4);
  std::memcpy(&hlen, f.base_ + 12, 4);
  if (version != kCacheFormatVersion) {
    fail("cache format version " + std::to_string(version) + ", this build reads " + std::to_string(kCacheFormatVersion));
  }
  if (16 + std::size_t(hlen) + 32 > size) fail("truncated cache entry (header)");
  if (verify) {
    Sha256 h;
    h.update(f.base_, size - 32);
    const auto d = h.digest();
    if (std::memcmp(d.data(), f.base_ + size - 32, 32) != 0) fail("checksum mismatch (corrupt cache entry)");
  }
  nlohmann::json header;
  try {
    header = nlohmann::json::parse(reinterpret_cast<const char*>(f.base_ + 16), reinterpret_cast<const char*>(f.base_ + 16 + hlen));
    f.hash_ = header.at("config_hash").get<std::string>();
    f.meta_ = header.at("meta");
    const std::size_t data0 = align_up(16 + hlen);
    for (const auto& a : header.at("arrays")) {
      const int code = a.at("code").get<int>();
      const std::string name = a.at("name").get<std::string>();
      if (code < int(CacheDType::kU8) || code > int(CacheDType::kI64)) fail("array '" + name + "' has an unknown dtype code " + std::to_string(code));
      Array arr{CacheDType(code), a.at("shape").get<std::vector<std::int64_t>>(), a.at("offset").get<std::size_t>(),
                a.at("bytes").get<std::size_t>()};
      // Overflow-safe: offset and length inside the data, and the length that of the shape.
      if (data0 > size - 32 || arr.offset > size - 32 - data0 || arr.bytes > size - 32 - data0 - arr.offset)
        fail("array '" + name + "' runs past the end");
      arr.offset += data0;
      std::size_t n = dtype_size(arr.dtype);
      for (const auto dim : arr.shape) {
        if (dim < 0 || (dim > 0 && n > arr.bytes / std::size_t(dim))) fail("array '" + name + "' has a shape larger than its bytes");
        n *= std::size_t(dim);
      }
      if (n != arr.bytes) fail("array '" + name + "' has a shape that does not match its bytes");
      f.arrays_[a.at("name").get<std::string>()] = arr;
    }
  } catch (const nlohmann::json::exception& e) {
    fail(std::string("malformed header: ") + e.what());
  }
  if (!expected_hash.empty() && f.hash_ != expected_hash) {
    fail("built with another data config (hash " + f.hash_.substr(0, 12) + ", expected " + expected_hash.substr(0, 12) + ")");
  }
  return f;
}

const CacheFile::Array& CacheFile::find(const std::string& name, CacheDType dtype) const {
  auto it = arrays_.find(name);
  if (it == arrays_.end()) throw InputError(path_.string() + ": no array '" + name + "'");
  if (it->second.dtype != dtype) {
    throw InputError(path_.string() + ": array '" + name + "' is " + dtype_name(it->second.dtype) + ", expected " +
                     dtype_name(dtype));
  }
  return it->second;
}

std::string peek_cache_hash(const fs::path& path) {
  try {
    return CacheFile::open(path, "", false).config_hash();
  } catch (const InputError&) {
    return "";
  }
}

}  // namespace motionlab::data
