// nuScenes JSON tables: a small valid table set (corpus/tables) is copied into the scratch folder once;
// the input's first byte picks the table it replaces, the rest is that table's text. load_tables then
// parses every table and resolves every token.
#include "data/nuscenes/tables.hpp"
#include "fuzz_util.hpp"

#ifndef MOTIONLAB_FUZZ_CORPUS
#error "MOTIONLAB_FUZZ_CORPUS: the tests/fuzz/corpus folder"
#endif

namespace {
const motionlab::fuzz::FileSet& tables() {
  static const motionlab::fuzz::FileSet set(
      std::filesystem::path(MOTIONLAB_FUZZ_CORPUS) / "tables/v1.0-fuzz", "v1.0-fuzz",
      {"scene.json", "sample.json", "sample_data.json", "ego_pose.json", "sample_annotation.json", "instance.json",
       "calibrated_sensor.json", "sensor.json", "category.json", "lidarseg.json"});
  return set;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::size_t which = tables().replace(data, size);
  motionlab::fuzz::expect_clean([&] { (void)motionlab::data::nuscenes::load_tables(motionlab::fuzz::scratch(), "v1.0-fuzz"); });
  tables().restore(which);
  return 0;
}
