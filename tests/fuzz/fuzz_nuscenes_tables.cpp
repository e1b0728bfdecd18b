// nuScenes JSON tables: a small valid table set (corpus/tables) is copied into the scratch folder once;
// the input's first byte picks the table it replaces, the rest is that table's text. load_tables then
// parses every table and resolves every token.
#include "data/nuscenes/tables.hpp"
#include "fuzz_util.hpp"

#ifndef MOTIONLAB_FUZZ_CORPUS
#error "MOTIONLAB_FUZZ_CORPUS: the tests/fuzz/corpus folder"
#endif

namespace {
const char* const kTables[] = {"scene", "sample", "sample_data", "ego_pose", "sample_annotation",
                               "instance", "calibrated_sensor", "sensor", "category", "lidarseg"};
constexpr std::size_t kCount = sizeof(kTables) / sizeof(kTables[0]);
std::string originals[kCount];
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  namespace fs = std::filesystem;
  const fs::path from = fs::path(MOTIONLAB_FUZZ_CORPUS) / "tables/v1.0-fuzz";
  const fs::path to = motionlab::fuzz::scratch() / "v1.0-fuzz";
  fs::create_directories(to);
  for (std::size_t i = 0; i < kCount; ++i) {
    std::ifstream in(from / (std::string(kTables[i]) + ".json"), std::ios::binary);
    originals[i].assign(std::istreambuf_iterator<char>(in), {});
    std::ofstream(to / (std::string(kTables[i]) + ".json"), std::ios::binary) << originals[i];
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::size_t which = data[0] % kCount;
  const auto table = motionlab::fuzz::scratch() / "v1.0-fuzz" / (std::string(kTables[which]) + ".json");
  motionlab::fuzz::write_bytes(table, data + 1, size - 1);
  motionlab::fuzz::expect_clean([&] { (void)motionlab::data::nuscenes::load_tables(motionlab::fuzz::scratch(), "v1.0-fuzz"); });
  std::ofstream(table, std::ios::binary | std::ios::trunc) << originals[which];
  return 0;
}
