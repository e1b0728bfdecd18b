// A protobuf (proto2) wire-format walker and writer for the few Waymo v1 messages motionlab reads
// (docs/waymo.md says why not libprotobuf). The walker visits the fields of one message in order, skips
// the unknown ones, takes repeated scalars packed or unpacked, and names the message path in every error.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace motionlab::data::waymo {

enum class WireType : int { kVarint = 0, kFixed64 = 1, kBytes = 2, kStartGroup = 3, kEndGroup = 4, kFixed32 = 5 };

class WireReader {
 public:
  // `where` prefixes every error ("FILE: record 0"); `path` is the message's name ("Frame.context").
  WireReader(std::string_view bytes, std::string where, std::string path);

  // Moves to the next field; false at the end of the message. InputError for a malformed key.
  bool next();
  int field() const { return field_; }
  WireType wire_type() const { return type_; }

  std::uint64_t varint();     // wire type 0
  std::int64_t int64();       // wire type 0, two's complement
  std::int32_t int32();       // wire type 0 (a negative value takes 10 bytes)
  double f64();               // wire type 1
  float f32();                // wire type 5
  std::string_view bytes();   // wire type 2
  std::string string() { return std::string(bytes()); }
  void skip();                // any wire type but groups (refused: proto2 groups are not in these messages)

  // Repeated scalars, appended: a packed run (wire type 2) or one unpacked value.
  void append(std::vector<double>& out);
  void append(std::vector<float>& out);
  void append(std::vector<std::int32_t>& out);

  // A reader of the current length-delimited field as a sub-message named `name` (appended to the path).
  WireReader message(const std::string& name);

  // Field names for the errors: table[f] names field f (nullptr or past the end: the number is used).
  void names(const char* const* table, int size) {
    names_ = table;
    names_size_ = size;
  }
  // One line: "<where>: <path>.<field name>: <what>" (the field's number where it has no name).
  [[noreturn]] void fail(const std::string& what) const;
  const std::string& path() const { return path_; }
  const std::string& where() const { return where_; }

 private:
  void expect(WireType type);
  std::uint64_t raw_varint();
  std::string_view take(std::size_t n);

  std::string_view bytes_;
  std::size_t at_ = 0;
  std::string where_, path_;
  int field_ = 0;
  WireType type_ = WireType::kVarint;
  const char* const* names_ = nullptr;
  int names_size_ = 0;
};

// Writes one message's fields in the order of the calls.
class WireWriter {
 public:
  void varint(int field, std::uint64_t v);
  void int64(int field, std::int64_t v) { varint(field, static_cast<std::uint64_t>(v)); }
  void f64(int field, double v);
  void f32(int field, float v);
  void bytes(int field, std::string_view v);
  void message(int field, const WireWriter& m) { bytes(field, m.out_); }
  void packed(int field, const std::vector<float>& v);
  void packed(int field, const std::vector<std::int32_t>& v);
  void unpacked(int field, const std::vector<double>& v);  // one wire-type-1 entry per value
  const std::string& str() const { return out_; }

 private:
  void key(int field, WireType type);
  void raw_varint(std::uint64_t v);
  std::string out_;
};

}  // namespace motionlab::data::waymo
