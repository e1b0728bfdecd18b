// The reader of PyTorch zip checkpoints: the golden reference checkpoint, crafted archives, rejections.
#include <gtest/gtest.h>

#include <cstring>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/torch_zip.hpp"
#include "support/testing.hpp"

using namespace motionlab;

namespace {

std::string golden_ckpt() {
  return (test::data_path("golden/reference-ckpt-seed1/weakmotionnet.pth")).string();
}

// A minimal stored (uncompressed) zip writer, enough to craft checkpoints.
std::string make_zip(const std::vector<std::pair<std::string, std::string>>& files) {
  std::string out, cd;
  auto le16 = [](std::string& s, std::uint16_t v) { s.append(reinterpret_cast<const char*>(&v), 2); };
  auto le32 = [](std::string& s, std::uint32_t v) { s.append(reinterpret_cast<const char*>(&v), 4); };
  for (const auto& [name, data] : files) {
    const std::uint32_t off = std::uint32_t(out.size());
    le32(out, 0x04034b50); le16(out, 20); le16(out, 0); le16(out, 0); le16(out, 0); le16(out, 0);
    le32(out, 0); le32(out, std::uint32_t(data.size())); le32(out, std::uint32_t(data.size()));
    le16(out, std::uint16_t(name.size())); le16(out, 0);
    out += name + data;
    le32(cd, 0x02014b50); le16(cd, 20); le16(cd, 20); le16(cd, 0); le16(cd, 0); le16(cd, 0); le16(cd, 0);
    le32(cd, 0); le32(cd, std::uint32_t(data.size())); le32(cd, std::uint32_t(data.size()));
    le16(cd, std::uint16_t(name.size())); le16(cd, 0); le16(cd, 0); le16(cd, 0); le16(cd, 0); le32(cd, 0);
    le32(cd, off);
    cd += name;
  }
  const std::uint32_t cd_off = std::uint32_t(out.size());
  out += cd;
  le32(out, 0x06054b50); le16(out, 0); le16(out, 0); le16(out, std::uint16_t(files.size()));
  le16(out, std::uint16_t(files.size())); le32(out, std::uint32_t(cd.size())); le32(out, cd_off); le16(out, 0);
  return out;
}

// Pickle (protocol 2) of {'w': tensor} with a 2x3 float tensor at storage key '0', transposed by `stride`.
std::string tensor_pickle(const std::string& global_module = "torch._utils",
                          const std::string& global_name = "_rebuild_tensor_v2", bool ordered = true) {
  using namespace std::string_literals;  // the opcodes hold NUL bytes
  std::string p = "\x80\x02"s;
  p += ordered ? "ccollections\nOrderedDict\n)R"s : "}"s;
  p += "(X\x01\x00\x00\x00w"s;
  p += "c" + global_module + "\n" + global_name + "\n";
  p += "((X\x07\x00\x00\x00storagectorch\nFloatStorage\nX\x01\x00\x00\x00"s + "0" + "X\x03\x00\x00\x00"s +
       "cpuK\x06tQ";
  p += "K\x00(K\x02K\x03t(K\x01K\x02t\x89"s + "ccollections\nOrderedDict\n)Rt";
  p += "Ru.";
  return p;
}

std::string floats(std::initializer_list<float> v) {
  std::string s(v.size() * 4, '\0');
  std::memcpy(s.data(), std::data(v), s.size());
  return s;
}

std::string error_of(const std::string& bytes) {
  return test::input_error_of([&] { parse_torch_checkpoint(bytes, "x.pth"); });
}

}  // namespace

TEST(TorchZip, ReadsTheReferenceCheckpoint) {
  const TorchCheckpoint ck = read_torch_checkpoint(golden_ckpt());
  EXPECT_EQ(ck.found_at, "model_state_dict");
  EXPECT_EQ(ck.other_keys, (std::vector<std::string>{"epoch"}));
  ASSERT_EQ(ck.state_dict.size(), 158u);
  EXPECT_EQ(ck.state_dict[0].first, "module.motion_pred.conv1.weight");
  EXPECT_EQ(ck.state_dict[0].second.shape, (std::vector<std::int64_t>{32, 32, 3, 3}));
  EXPECT_EQ(ck.state_dict[0].second.dtype, DType::kFloat32);
  bool saw_counter = false;
  for (const auto& [k, t] : ck.state_dict)
    if (k == "module.stpn.bn8_2.num_batches_tracked") {
      saw_counter = true;
      EXPECT_EQ(t.dtype, DType::kInt64);
      EXPECT_TRUE(t.shape.empty());
    }
  EXPECT_TRUE(saw_counter);
}

TEST(TorchZip, HandlesStridesAndPlainDicts) {
  // Storage 0..5 viewed as a (2, 3) tensor with strides (1, 2): the transpose of a (3, 2) matrix.
  const std::string zip = make_zip({{"a/data.pkl", tensor_pickle()}, {"a/data/0", floats({0, 1, 2, 3, 4, 5})}});
  const TorchCheckpoint ck = parse_torch_checkpoint(zip, "x.pth");
  ASSERT_EQ(ck.state_dict.size(), 1u);
  const NpyArray a = ck.state_dict[0].second.contiguous();
  EXPECT_EQ(a.shape, (std::vector<std::int64_t>{2, 3}));
  const float* v = a.as<float>();
  EXPECT_EQ(std::vector<float>(v, v + 6), (std::vector<float>{0, 2, 4, 1, 3, 5}));
  const std::string plain = make_zip({{"b/data.pkl", tensor_pickle("torch._utils", "_rebuild_tensor_v2", false)},
                                      {"b/data/0", floats({0, 1, 2, 3, 4, 5})}});
  EXPECT_EQ(parse_torch_checkpoint(plain, "x.pth").found_at, "<top level>");
}

TEST(TorchZip, RefusesForeignClassesAndBrokenFiles) {
  const std::string data0 = floats({0, 1, 2, 3, 4, 5});
  EXPECT_NE(error_of(make_zip({{"a/data.pkl", tensor_pickle("os", "system")}, {"a/data/0", data0}}))
                .find("foreign class os.system"),
            std::string::npos);
  EXPECT_NE(error_of(make_zip({{"a/data.pkl", tensor_pickle("builtins", "eval")}, {"a/data/0", data0}}))
                .find("foreign class builtins.eval"),
            std::string::npos);
  EXPECT_NE(error_of(make_zip({{"a/data.pkl", tensor_pickle()}})).find("storage '0' is missing"), std::string::npos);
  EXPECT_NE(error_of(make_zip({{"a/data.pkl", tensor_pickle()}, {"a/data/0", floats({0, 1, 2})}})).find("fewer bytes"),
            std::string::npos);
  EXPECT_NE(error_of(make_zip({{"a/other.txt", "x"}})).find("no data.pkl"), std::string::npos);
  std::string pk = tensor_pickle();
  EXPECT_NE(error_of(make_zip({{"a/data.pkl", pk.substr(0, pk.size() / 2)}, {"a/data/0", data0}}))
                .find("x.pth: not a readable PyTorch checkpoint: pickle"),
            std::string::npos);
  EXPECT_NE(error_of("PK\x03\x04 not really a zip, just some bytes").find("no zip end-of-directory"),
            std::string::npos);
  EXPECT_NE(error_of("tiny").find("too small"), std::string::npos);
  const std::string whole = read_file(golden_ckpt());
  EXPECT_NE(error_of(whole.substr(0, whole.size() / 2)).find("not a readable PyTorch checkpoint"), std::string::npos);
  EXPECT_NE(error_of(whole.substr(0, whole.size() - 30)).find("not a readable PyTorch checkpoint"), std::string::npos);
}

// A zip64 extra field whose own length claims more than the entry's extra block holds (found by the fuzz
// target: it read 8 bytes past the file): refused in one line, nothing read outside the bytes.
TEST(TorchZip, AZip64FieldLongerThanItsExtraBlockIsRefused) {
  const std::string file =
      read_file(std::filesystem::path(MOTIONLAB_SOURCE_DIR) / "tests/fuzz/corpus/torch_zip/hostile_extra_past_block.pth");
  ASSERT_EQ(file.size(), 74u);
  const std::string bytes(file.data(), file.size());  // an allocation of exactly these bytes: ASan sees a read past them
  const std::string e = error_of(bytes);
  EXPECT_NE(e.find("x.pth"), std::string::npos) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}
