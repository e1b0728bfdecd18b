// Sample cache entries (.mlc): header, array table, checksum, and the sample record read from them. The
// first byte chooses whether the checksum is verified (prepare) or not (training reads).
#include "data/cache.hpp"
#include "data/sample_record.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const auto file = motionlab::fuzz::scratch() / "entry.mlc";
  motionlab::fuzz::write_bytes(file, data + 1, size - 1);
  motionlab::fuzz::expect_clean([&] {
    const auto f = motionlab::data::CacheFile::open(file, "", (data[0] & 1) != 0);
    const auto r = motionlab::data::read_sample(f);
    (void)r;
  });
  return 0;
}
