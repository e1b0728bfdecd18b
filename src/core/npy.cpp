#include "core/npy.hpp"

#include <cstdint>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "core/error.hpp"
#include "core/fs.hpp"

namespace motionlab {

std::size_t dtype_size(DType t) {
  switch (t) {
    case DType::kFloat32: return 4;
    case DType::kFloat64: return 8;
    case DType::kInt32: return 4;
    case DType::kInt64: return 8;
    case DType::kUInt8: return 1;
    case DType::kBool: return 1;
  }
  return 0;
}

const char* dtype_name(DType t) {
  switch (t) {
    case DType::kFloat32: return "float32";
    case DType::kFloat64: return "float64";
    case DType::kInt32: return "int32";
    case DType::kInt64: return "int64";
    case DType::kUInt8: return "uint8";
    case DType::kBool: return "bool";
  }
  return "?";
}

const char* dtype_descr(DType t) {
  switch (t) {
    case DType::kFloat32: return "<f4";
    case DType::kFloat64: return "<f8";
    case DType::kInt32: return "<i4";
    case DType::kInt64: return "<i8";
    case DType::kUInt8: return "|u1";
    case DType::kBool: return "|b1";
  }
  return "?";
}

std::int64_t NpyArray::numel() const {
  // A zero dimension makes the array empty whatever the others are; otherwise the product saturates
  // (a header's shape can overflow int64: a fuzzer found (19, 33, 9189, ..., 0, 36)), and the readers'
  // size check then refuses it.
  for (auto d : shape)
    if (d == 0) return 0;
  std::int64_t n = 1;
  for (auto d : shape)
    if (__builtin_mul_overflow(n, d, &n)) return INT64_MAX;
  return n;
}

NpyArray NpyArray::zeros(DType dtype, std::vector<std::int64_t> shape) {
  NpyArray a;
  a.dtype = dtype;
  a.shape = std::move(shape);
  for (auto d : a.shape)
    if (d < 0) throw std::invalid_argument("NpyArray::zeros: negative dimension");
  a.data.assign(std::size_t(a.numel()) * dtype_size(dtype), 0);
  return a;
}

void require_finite(const NpyArray& a, const std::string& name) {
  auto scan = [&](const auto* v) {
    for (std::int64_t i = 0; i < a.numel(); ++i)
      if (!std::isfinite(v[i]))
        throw InputError(name + ": " + (std::isnan(v[i]) ? "NaN" : "Inf") + " at flat index " + std::to_string(i) + " of " +
                         shape_string(a.shape));
  };
  if (a.dtype == DType::kFloat32) scan(a.as<float>());
  else if (a.dtype == DType::kFloat64) scan(a.as<double>());
}

std::string shape_string(const std::vector<std::int64_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) {
    if (i) s += ", ";
    s += std::to_string(shape[i]);
  }
  if (shape.size() == 1) s += ",";
  return s + ")";
}

namespace {

[[noreturn]] void bad(const std::string& name, const std::string& what) {
  throw InputError(name + ": not a supported .npy file: " + what);
}

// Minimal parser for the header dict numpy writes: {'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }
struct HeaderParser {
  std::string_view s;
  std::size_t i = 0;
  const std::string& name;

  void ws() {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\n')) ++i;
  }
  bool eat(char c) {
    ws();
    if (i < s.size() && s[i] == c) {
      ++i;
      return true;
    }
    return false;
  }
  void expect(char c) {
    if (!eat(c)) bad(name, std::string("malformed header, expected '") + c + "'");
  }
  std::string str() {
    ws();
    if (i >= s.size() || (s[i] != '\'' && s[i] != '"')) bad(name, "malformed header, expected a string");
    const char q = s[i++];
    const std::size_t b = i;
    while (i < s.size() && s[i] != q) ++i;
    if (i >= s.size()) bad(name, "malformed header, unterminated string");
    return std::string(s.substr(b, i++ - b));
  }
  std::string word() {
    ws();
    const std::size_t b = i;
    while (i < s.size() && std::isalnum(static_cast<unsigned char>(s[i]))) ++i;
    return std::string(s.substr(b, i - b));
  }
  std::vector<std::int64_t> tuple() {
    expect('(');
    std::vector<std::int64_t> out;
    while (!eat(')')) {
      const std::string w = word();
      if (w.empty() || w.find_first_not_of("0123456789") != std::string::npos)
        bad(name, "malformed shape in header");
      if (w.size() > 15) bad(name, "dimension too large in header");
      out.push_back(std::stoll(w));
      if (!eat(',')) {
        expect(')');
        break;
      }
    }
    return out;
  }
};

}  // namespace

NpyArray parse_npy(std::string_view bytes, const std::string& name) {
  static const char kMagic[] = "\x93NUMPY";
  if (bytes.size() < 10 || std::memcmp(bytes.data(), kMagic, 6) != 0) bad(name, "missing \\x93NUMPY magic");
  const int major = static_cast<unsigned char>(bytes[6]);
  std::size_t header_len = 0, offset = 0;
  if (major == 1) {
    header_len = std::size_t(static_cast<unsigned char>(bytes[8])) |
                 (std::size_t(static_cast<unsigned char>(bytes[9])) << 8);
    offset = 10;
  } else if (major == 2 || major == 3) {
    if (bytes.size() < 12) bad(name, "truncated header");
    for (int k = 0; k < 4; ++k) header_len |= std::size_t(static_cast<unsigned char>(bytes[8 + k])) << (8 * k);
    offset = 12;
  } else {
    bad(name, "format version " + std::to_string(major) + " (1, 2 and 3 are supported)");
  }
  if (bytes.size() < offset + header_len) bad(name, "truncated header");
  HeaderParser p{bytes.substr(offset, header_len), 0, name};

  std::string descr;
  bool have_descr = false, have_order = false, have_shape = false, fortran = false;
  std::vector<std::int64_t> shape;
  p.expect('{');
  while (!p.eat('}')) {
    const std::string key = p.str();
    p.expect(':');
    if (key == "descr") {
      descr = p.str();
      have_descr = true;
    } else if (key == "fortran_order") {
      const std::string w = p.word();
      if (w != "True" && w != "False") bad(name, "malformed fortran_order");
      fortran = w == "True";
      have_order = true;
    } else if (key == "shape") {
      shape = p.tuple();
      have_shape = true;
    } else {
      bad(name, "unexpected header key '" + key + "'");
    }
    if (!p.eat(',')) {
      p.expect('}');
      break;
    }
  }
  if (!have_descr || !have_order || !have_shape) bad(name, "header lacks descr, fortran_order or shape");
  if (fortran) bad(name, "Fortran-order arrays are not supported (save with np.ascontiguousarray)");

  NpyArray a;
  if (descr == "<f4") a.dtype = DType::kFloat32;
  else if (descr == "<f8") a.dtype = DType::kFloat64;
  else if (descr == "<i4") a.dtype = DType::kInt32;
  else if (descr == "<i8") a.dtype = DType::kInt64;
  else if (descr == "|u1" || descr == "<u1") a.dtype = DType::kUInt8;
  else if (descr == "|b1") a.dtype = DType::kBool;
  else if (!descr.empty() && descr[0] == '>')
    bad(name, "big-endian dtype '" + descr + "' (only little-endian is supported)");
  else
    bad(name, "dtype '" + descr + "' (supported: float32, float64, int32, int64, uint8, bool)");
  a.shape = shape;

  const std::size_t data_offset = offset + header_len;
  // Guard the size product against overflow before trusting it.
  long double expected = dtype_size(a.dtype);
  for (auto d : shape) expected *= static_cast<long double>(d);
  const std::size_t have = bytes.size() - data_offset;
  if (expected != static_cast<long double>(have))
  {
    char want[64];  // may exceed 2^64 (a shape the fuzzer made up): printed as a real, never cast
    std::snprintf(want, sizeof want, "%.0Lf", expected);
    bad(name, "data size " + std::to_string(have) + " bytes does not match shape " + shape_string(shape) +
                  " of " + dtype_name(a.dtype) + " (" + want + " bytes)");
  }
  a.data.assign(bytes.begin() + data_offset, bytes.end());
  if (a.dtype == DType::kBool)
    for (auto v : a.data)
      if (v > 1) bad(name, "bool array holds a value other than 0 or 1");
  return a;
}

std::string serialize_npy(const NpyArray& a) {
  if (std::size_t(a.numel()) * dtype_size(a.dtype) != a.data.size())
    throw std::invalid_argument("serialize_npy: data size does not match the shape");
  std::string header = std::string("{'descr': '") + dtype_descr(a.dtype) +
                       "', 'fortran_order': False, 'shape': " + shape_string(a.shape) + ", }";
  // Pad so that the data starts on a 64-byte boundary, as numpy does; the header ends in '\n'.
  const std::size_t prefix = 10;
  std::size_t total = prefix + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += char(header.size() & 0xFF);
  out += char((header.size() >> 8) & 0xFF);
  out += header;
  out.append(reinterpret_cast<const char*>(a.data.data()), a.data.size());
  return out;
}

NpyArray read_npy(const std::filesystem::path& path) { return parse_npy(read_file(path, kMaxNpyBytes), path.string()); }

void write_npy(const std::filesystem::path& path, const NpyArray& array) {
  write_file_atomic(path, serialize_npy(array));
}

}  // namespace motionlab
