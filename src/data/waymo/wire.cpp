#include "data/waymo/wire.hpp"

#include <cstring>

#include <fmt/format.h>

#include "core/error.hpp"

namespace motionlab::data::waymo {

WireReader::WireReader(std::string_view bytes, std::string where, std::string path)
    : bytes_(bytes), where_(std::move(where)), path_(std::move(path)) {}

void WireReader::fail(const std::string& what) const {
  if (field_ > 0 && field_ < names_size_ && names_[field_] != nullptr)
    throw InputError(fmt::format("{}: {}.{}: {}", where_, path_, names_[field_], what));
  if (field_ > 0) throw InputError(fmt::format("{}: {} field {}: {}", where_, path_, field_, what));
  throw InputError(fmt::format("{}: {}: {}", where_, path_, what));
}

std::uint64_t WireReader::raw_varint() {
  std::uint64_t v = 0;
  for (int shift = 0; shift < 64; shift += 7) {
    if (at_ >= bytes_.size()) fail("truncated varint");
    const auto b = static_cast<unsigned char>(bytes_[at_++]);
    if (shift == 63 && (b & 0x7E) != 0) fail("varint overflows 64 bits");
    v |= std::uint64_t(b & 0x7F) << shift;
    if ((b & 0x80) == 0) return v;
  }
  fail("varint longer than 10 bytes");
}

std::string_view WireReader::take(std::size_t n) {
  if (bytes_.size() - at_ < n)
    fail(fmt::format("truncated ({} bytes needed, {} left)", n, bytes_.size() - at_));
  const auto v = bytes_.substr(at_, n);
  at_ += n;
  return v;
}

bool WireReader::next() {
  if (at_ >= bytes_.size()) return false;
  field_ = 0;
  const std::uint64_t key = raw_varint();
  const auto type = static_cast<int>(key & 7);
  const std::uint64_t field = key >> 3;
  if (field == 0 || field > 0x1FFFFFFF) fail(fmt::format("bad field number {}", field));
  field_ = static_cast<int>(field);
  if (type == 6 || type == 7) fail(fmt::format("bad wire type {}", type));
  type_ = static_cast<WireType>(type);
  return true;
}

void WireReader::expect(WireType type) {
  if (type_ != type)
    fail(fmt::format("wire type {}, expected {}", static_cast<int>(type_), static_cast<int>(type)));
}

std::uint64_t WireReader::varint() {
  expect(WireType::kVarint);
  return raw_varint();
}

std::int64_t WireReader::int64() { return static_cast<std::int64_t>(varint()); }

std::int32_t WireReader::int32() {
  const auto v = static_cast<std::int64_t>(varint());
  if (v < INT32_MIN || v > INT32_MAX) fail(fmt::format("{} is out of the int32 range", v));
  return static_cast<std::int32_t>(v);
}

double WireReader::f64() {
  expect(WireType::kFixed64);
  const auto s = take(8);
  std::uint64_t u = 0;
  for (int i = 7; i >= 0; --i) u = (u << 8) | static_cast<unsigned char>(s[i]);
  double v;
  std::memcpy(&v, &u, 8);
  return v;
}

float WireReader::f32() {
  expect(WireType::kFixed32);
  const auto s = take(4);
  std::uint32_t u = 0;
  for (int i = 3; i >= 0; --i) u = (u << 8) | static_cast<unsigned char>(s[i]);
  float v;
  std::memcpy(&v, &u, 4);
  return v;
}

std::string_view WireReader::bytes() {
  expect(WireType::kBytes);
  const std::uint64_t n = raw_varint();
  if (n > bytes_.size() - at_) fail(fmt::format("length {} past the end of the message ({} bytes left)", n, bytes_.size() - at_));
  return take(static_cast<std::size_t>(n));
}

void WireReader::skip() {
  switch (type_) {
    case WireType::kVarint: raw_varint(); break;
    case WireType::kFixed64: take(8); break;
    case WireType::kFixed32: take(4); break;
    case WireType::kBytes: bytes(); break;
    default: fail("groups are not supported");
  }
}

void WireReader::append(std::vector<double>& out) {
  if (type_ == WireType::kFixed64) {
    out.push_back(f64());
    return;
  }
  const auto run = bytes();
  if (run.size() % 8 != 0) fail(fmt::format("packed doubles: {} bytes is not a multiple of 8", run.size()));
  if (run.empty()) return;
  const std::size_t n0 = out.size();
  out.resize(n0 + run.size() / 8);
  std::memcpy(out.data() + n0, run.data(), run.size());  // little-endian host (x86-64, aarch64)
}

void WireReader::append(std::vector<float>& out) {
  if (type_ == WireType::kFixed32) {
    out.push_back(f32());
    return;
  }
  const auto run = bytes();
  if (run.size() % 4 != 0) fail(fmt::format("packed floats: {} bytes is not a multiple of 4", run.size()));
  if (run.empty()) return;
  const std::size_t n0 = out.size();
  out.resize(n0 + run.size() / 4);
  std::memcpy(out.data() + n0, run.data(), run.size());
}

void WireReader::append(std::vector<std::int32_t>& out) {
  if (type_ == WireType::kVarint) {
    out.push_back(int32());
    return;
  }
  const auto run = bytes();
  WireReader packed(run, where_, path_);
  packed.field_ = field_;
  while (packed.at_ < run.size()) {
    const auto v = static_cast<std::int64_t>(packed.raw_varint());
    if (v < INT32_MIN || v > INT32_MAX) fail(fmt::format("{} is out of the int32 range", v));
    out.push_back(static_cast<std::int32_t>(v));
  }
}

WireReader WireReader::message(const std::string& name) {
  const auto sub = bytes();
  return WireReader(sub, where_, path_ + "." + name);
}

// ---- writer ----

void WireWriter::raw_varint(std::uint64_t v) {
  while (v >= 0x80) {
    out_.push_back(static_cast<char>((v & 0x7F) | 0x80));
    v >>= 7;
  }
  out_.push_back(static_cast<char>(v));
}

void WireWriter::key(int field, WireType type) {
  raw_varint((static_cast<std::uint64_t>(field) << 3) | static_cast<std::uint64_t>(type));
}

void WireWriter::varint(int field, std::uint64_t v) {
  key(field, WireType::kVarint);
  raw_varint(v);
}

void WireWriter::f64(int field, double v) {
  key(field, WireType::kFixed64);
  char b[8];
  std::memcpy(b, &v, 8);
  out_.append(b, 8);
}

void WireWriter::f32(int field, float v) {
  key(field, WireType::kFixed32);
  char b[4];
  std::memcpy(b, &v, 4);
  out_.append(b, 4);
}

void WireWriter::bytes(int field, std::string_view v) {
  key(field, WireType::kBytes);
  raw_varint(v.size());
  out_.append(v.data(), v.size());
}

void WireWriter::packed(int field, const std::vector<float>& v) {
  bytes(field, std::string_view(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float)));
}

void WireWriter::packed(int field, const std::vector<std::int32_t>& v) {
  WireWriter run;
  for (const auto x : v) run.raw_varint(static_cast<std::uint64_t>(static_cast<std::int64_t>(x)));
  bytes(field, run.out_);
}

void WireWriter::unpacked(int field, const std::vector<double>& v) {
  for (const double x : v) f64(field, x);
}

}  // namespace motionlab::data::waymo
