// Waymo v1 segments: the TFRecord framing (both CRCs), the Frame wire-format walker and the range images
// (zlib, MatrixFloat, points). The first byte picks the entry: even = a whole file (records checked by
// their CRCs, so mostly the framing), odd = one Frame's bytes straight into the walker and the decoder.
#include "data/waymo/frame.hpp"
#include "data/waymo/range_image.hpp"
#include "data/waymo/tfrecord.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  namespace w = motionlab::data::waymo;
  w::RangeImageOptions options;
  options.second_return = (data[0] & 2) != 0;
  options.max_image_bytes = std::size_t(4) << 20;
  motionlab::fuzz::expect_clean([&] {
    std::vector<std::string_view> records;
    if (data[0] & 1) records.push_back(bytes);
    else records = w::split_tfrecords(bytes, "fuzz.tfrecord");
    for (const auto r : records) {
      const w::Frame f = w::parse_frame(r, "fuzz.tfrecord: record 0");
      const auto p = w::frame_points(f, "fuzz.tfrecord: record 0", options);
      volatile float sum = 0;
      for (const float v : p.xyz) sum = sum + v;
    }
  });
  return 0;
}
