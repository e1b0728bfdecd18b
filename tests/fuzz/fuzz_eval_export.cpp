// Evaluation exports (`eval metrics --inputs`): a small valid export (corpus/export) is copied once; the
// input's first byte picks the array it replaces, the rest is that .npy. read_export checks names, dtypes,
// shapes and values; then every sample is scored.
#include "eval/export.hpp"
#include "eval/metrics.hpp"
#include "fuzz_util.hpp"

#ifndef MOTIONLAB_FUZZ_CORPUS
#error "MOTIONLAB_FUZZ_CORPUS: the tests/fuzz/corpus folder"
#endif

namespace {
const char* const kArrays[] = {"eval_gt_disp.npy", "eval_valid.npy", "eval_pred_disp_0p5s.npy",
                               "eval_fgbg_logits.npy", "eval_cat_map.npy", "eval_non_empty.npy", "eval_samples.json"};
constexpr std::size_t kCount = sizeof(kArrays) / sizeof(kArrays[0]);
std::string originals[kCount];
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  namespace fs = std::filesystem;
  const fs::path from = fs::path(MOTIONLAB_FUZZ_CORPUS) / "export";
  const fs::path to = motionlab::fuzz::scratch() / "export";
  fs::create_directories(to);
  for (std::size_t i = 0; i < kCount; ++i) {
    std::ifstream in(from / kArrays[i], std::ios::binary);
    originals[i].assign(std::istreambuf_iterator<char>(in), {});
    std::ofstream(to / kArrays[i], std::ios::binary) << originals[i];
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::size_t which = data[0] % kCount;
  const auto dir = motionlab::fuzz::scratch() / "export";
  motionlab::fuzz::write_bytes(dir / kArrays[which], data + 1, size - 1);
  motionlab::fuzz::expect_clean([&] {
    const auto in = motionlab::eval::read_export(dir);
    motionlab::eval::Evaluator ev;
    for (std::int64_t n = 0; n < in.N; ++n) ev.add(in.sample(n));
    (void)ev.result();
  });
  std::ofstream(dir / kArrays[which], std::ios::binary | std::ios::trunc) << originals[which];
  return 0;
}
