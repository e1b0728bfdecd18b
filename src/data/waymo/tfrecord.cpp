#include "data/waymo/tfrecord.hpp"

#include <array>
#include <cerrno>
#include <cstring>

#include <unistd.h>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/fs.hpp"

namespace motionlab::data::waymo {
namespace {

// Slicing-by-8 tables: table[0] is the byte-wise table, table[k][i] the CRC of byte i followed by k zeros.
struct Crc32cTables {
  std::array<std::array<std::uint32_t, 256>, 8> t{};
  Crc32cTables() {
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
      t[0][i] = c;
    }
    for (std::uint32_t i = 0; i < 256; ++i)
      for (int k = 1; k < 8; ++k) t[k][i] = (t[k - 1][i] >> 8) ^ t[0][t[k - 1][i] & 0xFF];
  }
};

const Crc32cTables& tables() {
  static const Crc32cTables tables;
  return tables;
}

std::uint64_t load_u64(const char* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(p[i]);
  return v;
}

std::uint32_t load_u32(const char* p) {
  std::uint32_t v = 0;
  for (int i = 3; i >= 0; --i) v = (v << 8) | static_cast<unsigned char>(p[i]);
  return v;
}

void store_u64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

void store_u32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}

}  // namespace

namespace {

// The data length a 12-byte record header gives, checked against its CRC and the bytes left after it.
std::uint64_t record_length(const char* header, std::uint64_t left, const std::string& where) {
  const std::uint64_t length = load_u64(header);
  const std::uint32_t stored = load_u32(header + 8);
  const std::uint32_t computed = mask_crc(crc32c(std::string_view(header, 8)));
  if (stored != computed)
    throw InputError(fmt::format("{}: length CRC mismatch (stored 0x{:08X}, computed 0x{:08X})", where, stored, computed));
  if (length > left || left - length < 4)
    throw InputError(fmt::format("{}: truncated record (length {} needs {} bytes, {} left)", where, length, length + 4, left));
  return length;
}

void check_data_crc(std::string_view data, const char* crc, const std::string& where) {
  const std::uint32_t stored = load_u32(crc);
  const std::uint32_t computed = mask_crc(crc32c(data));
  if (stored != computed)
    throw InputError(fmt::format("{}: data CRC mismatch (stored 0x{:08X}, computed 0x{:08X})", where, stored, computed));
}

}  // namespace

std::uint32_t crc32c(std::string_view bytes) {
  const auto& t = tables().t;
  std::uint32_t c = 0xFFFFFFFFu;
  const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
  std::size_t n = bytes.size();
  while (n >= 8) {
    const std::uint32_t lo = c ^ (std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
                                  std::uint32_t(p[3]) << 24);
    c = t[7][lo & 0xFF] ^ t[6][(lo >> 8) & 0xFF] ^ t[5][(lo >> 16) & 0xFF] ^ t[4][lo >> 24] ^ t[3][p[4]] ^
        t[2][p[5]] ^ t[1][p[6]] ^ t[0][p[7]];
    p += 8;
    n -= 8;
  }
  while (n-- > 0) c = t[0][(c ^ *p++) & 0xFF] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::uint32_t mask_crc(std::uint32_t crc) { return ((crc >> 15) | (crc << 17)) + 0xA282EAD8u; }

std::vector<std::string_view> split_tfrecords(std::string_view bytes, const std::string& file) {
  std::vector<std::string_view> records;
  std::size_t at = 0;
  while (at < bytes.size()) {
    const std::string where = fmt::format("{}: record {} (byte {})", file, records.size(), at);
    if (bytes.size() - at < 12)
      throw InputError(fmt::format("{}: truncated header ({} of 12 bytes)", where, bytes.size() - at));
    const auto length = static_cast<std::size_t>(record_length(bytes.data() + at, bytes.size() - at - 12, where));
    const std::string_view data = bytes.substr(at + 12, length);
    check_data_crc(data, bytes.data() + at + 12 + length, where);
    records.push_back(data);
    at += 12 + length + 4;
  }
  return records;
}

TfRecordReader::TfRecordReader(const std::filesystem::path& path) : file_(path.string()) {
  const OpenFile f = open_regular_file(path, std::uint64_t(1) << 40);
  fd_ = f.fd;
  size_ = f.size;
}

TfRecordReader::~TfRecordReader() {
  if (fd_ >= 0) ::close(fd_);
}

std::string TfRecordReader::where() const { return fmt::format("{}: record {}", file_, index_ == 0 ? 0 : index_ - 1); }

namespace {

void read_exact(int fd, std::uint64_t offset, char* out, std::size_t n, const std::string& file) {
  std::size_t got = 0;
  while (got < n) {
    const ssize_t r = ::pread(fd, out + got, n - got, static_cast<off_t>(offset + got));
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) throw RuntimeFailure(fmt::format("{}: read failed: {}", file, std::strerror(errno)));
    if (r == 0) throw InputError(fmt::format("{}: the file shrank while it was read", file));
    got += static_cast<std::size_t>(r);
  }
}

}  // namespace

bool TfRecordReader::next(std::string& out) {
  if (at_ >= size_) return false;
  const std::string where = fmt::format("{}: record {} (byte {})", file_, index_, at_);
  if (size_ - at_ < 12) throw InputError(fmt::format("{}: truncated header ({} of 12 bytes)", where, size_ - at_));
  char header[12];
  read_exact(fd_, at_, header, 12, file_);
  const std::uint64_t length = record_length(header, size_ - at_ - 12, where);
  out.resize(static_cast<std::size_t>(length) + 4);
  read_exact(fd_, at_ + 12, out.data(), out.size(), file_);
  char crc[4];
  std::memcpy(crc, out.data() + length, 4);
  out.resize(static_cast<std::size_t>(length));
  check_data_crc(out, crc, where);
  at_ += 12 + length + 4;
  ++index_;
  return true;
}

std::string join_tfrecords(const std::vector<std::string>& records) {
  std::string out;
  for (const auto& r : records) {
    std::string header;
    store_u64(header, r.size());
    out += header;
    store_u32(out, mask_crc(crc32c(header)));
    out += r;
    store_u32(out, mask_crc(crc32c(r)));
  }
  return out;
}

}  // namespace motionlab::data::waymo
