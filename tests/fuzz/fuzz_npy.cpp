// .npy arrays (labels, evaluation inputs, BEV maps, loss inputs).
#include "core/npy.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  motionlab::fuzz::expect_clean([&] {
    const auto a = motionlab::parse_npy(bytes, "fuzz.npy");
    motionlab::require_finite(a, "fuzz.npy");
    (void)motionlab::serialize_npy(a);
  });
  return 0;
}
