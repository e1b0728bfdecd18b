// PyTorch checkpoints (torch.save zip + pickle): the reference weights `model import` reads.
#include "core/torch_zip.hpp"
#include "fuzz_util.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  motionlab::fuzz::expect_clean([&] { (void)motionlab::parse_torch_checkpoint(bytes, "fuzz.pth"); });
  return 0;
}
