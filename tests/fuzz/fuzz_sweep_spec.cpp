// Sweep specs: the input is the spec file; its base may name base.yaml, a valid tiny experiment beside it.
#include "fuzz_util.hpp"
#include "sweep/spec.hpp"

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  std::ofstream(motionlab::fuzz::scratch() / "base.yaml") << "method: selfmotion_ng\nprofile: tiny\ntrain: {epochs: 2}\n";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = motionlab::fuzz::scratch() / "spec.yaml";
  motionlab::fuzz::write_bytes(file, data, size);
  motionlab::fuzz::expect_clean([&] {
    const auto spec = motionlab::sweep::read_sweep(file);
    const auto jobs = motionlab::sweep::expand(spec);
    if (jobs.size() > 100000) std::abort();  // expand is bounded by the spec's own limits
  });
  return 0;
}
