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
const motionlab::fuzz::FileSet& arrays() {
  static const motionlab::fuzz::FileSet set(
      std::filesystem::path(MOTIONLAB_FUZZ_CORPUS) / "export", "export",
      {"eval_gt_disp.npy", "eval_valid.npy", "eval_pred_disp_0p5s.npy", "eval_fgbg_logits.npy", "eval_cat_map.npy",
       "eval_non_empty.npy", "eval_samples.json"});
  return set;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::size_t which = arrays().replace(data, size);
  motionlab::fuzz::expect_clean([&] {
    const auto in = motionlab::eval::read_export(arrays().dir());
    motionlab::eval::Evaluator ev;
    for (std::int64_t n = 0; n < in.N; ++n) ev.add(in.sample(n));
    (void)ev.result();
  });
  arrays().restore(which);
  return 0;
}
