// .pcd.bin / KITTI .bin point files: the first byte picks 4 or 5 floats per point, the rest is the file.
#include "data/pointcloud.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  motionlab::fuzz::expect_clean([&] {
    const auto c = motionlab::data::parse_pcd_bin(bytes, "fuzz.pcd.bin", (data[0] & 1) ? 5 : 4);
    volatile float sum = 0;
    for (const float v : c.xyz) sum = sum + v;
  });
  return 0;
}
