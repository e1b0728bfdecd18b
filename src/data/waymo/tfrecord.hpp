// TFRecord files (the Waymo Open Dataset v1 container): a sequence of records without a file header; each
// record is an 8-byte little-endian length, the masked CRC32C of those 8 bytes, the data, and the masked
// CRC32C of the data (docs/waymo.md; spec: Waymo §1). Both CRCs are checked on reading.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace motionlab::data::waymo {

// CRC32C (Castagnoli, reflected 0x82F63B78, init and final XOR 0xFFFFFFFF): crc32c("123456789") = 0xE3069283.
std::uint32_t crc32c(std::string_view bytes);
// TFRecord's mask: rotate right by 15, add 0xA282EAD8.
std::uint32_t mask_crc(std::uint32_t crc);

// The records of a whole file's bytes, as views into `bytes` (which must outlive them). InputError naming
// `file` and the record (0-based, with its byte offset) for a truncated header or record, a length CRC or
// data CRC that does not match (stored and computed values), or a length past the end of the file.
std::vector<std::string_view> split_tfrecords(std::string_view bytes, const std::string& file);

// Reads the records of a file one at a time (a real segment is about 1 GB: never read whole). Same checks
// and errors as split_tfrecords; the file is refused at open when missing or not a regular file.
class TfRecordReader {
 public:
  explicit TfRecordReader(const std::filesystem::path& path);
  ~TfRecordReader();
  TfRecordReader(const TfRecordReader&) = delete;
  TfRecordReader& operator=(const TfRecordReader&) = delete;
  // The next record's data into `out`; false at the end of the file.
  bool next(std::string& out);
  std::size_t index() const { return index_; }  // records read so far
  std::uint64_t offset() const { return at_; }    // the byte offset of the next record
  // Continue at a record's offset (one offset() gave), as record number `index`.
  void seek(std::uint64_t offset, std::size_t index) {
    at_ = offset;
    index_ = index;
  }
  // "FILE: record N" of the record last read (for the errors of its parser).
  std::string where() const;

 private:
  std::string file_;
  int fd_ = -1;
  std::uint64_t size_ = 0, at_ = 0;
  std::size_t index_ = 0;
};

// The bytes of a TFRecord file holding `records` in order (both CRCs written).
std::string join_tfrecords(const std::vector<std::string>& records);

}  // namespace motionlab::data::waymo
