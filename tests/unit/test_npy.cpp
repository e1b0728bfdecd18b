// .npy I/O: round trips of every supported dtype, numpy-written golden files, and clear rejections.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/npy.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using motionlab::test::TempDir;

namespace {
std::string golden(const std::string& name) {
  return (test::data_path("golden/reference-seed0") / name).string();
}
std::string error_of(const std::string& bytes) {
  return test::input_error_of([&] { parse_npy(bytes, "x.npy"); });
}
}  // namespace

TEST(Npy, RoundTripEveryDtype) {
  TempDir d;
  const std::vector<DType> types = {DType::kFloat32, DType::kFloat64, DType::kInt32,
                                    DType::kInt64,   DType::kUInt8,   DType::kBool};
  for (DType t : types) {
    for (const std::vector<std::int64_t>& shape :
         {std::vector<std::int64_t>{}, {0}, {5}, {2, 3}, {2, 1, 4}, {3, 0, 2}}) {
      NpyArray a = NpyArray::zeros(t, shape);
      for (std::size_t i = 0; i < a.data.size(); ++i) a.data[i] = std::uint8_t(t == DType::kBool ? i % 2 : i * 37 + 1);
      const auto p = d / "a.npy";
      write_npy(p, a);
      const NpyArray b = read_npy(p);
      EXPECT_EQ(b.dtype, t);
      EXPECT_EQ(b.shape, shape);
      EXPECT_EQ(b.data, a.data);
      // The data starts on a 64-byte boundary as numpy writes it.
      EXPECT_EQ((read_file(p).size() - a.data.size()) % 64, 0u);
    }
  }
}

TEST(Npy, ReadsNumpyWrittenGoldenFiles) {
  const NpyArray disp = read_npy(golden("disp_pred.npy"));
  EXPECT_EQ(disp.dtype, DType::kFloat32);
  EXPECT_EQ(disp.shape, (std::vector<std::int64_t>{2, 256, 256}));
  double sum_abs = 0;
  for (std::int64_t i = 0; i < disp.numel(); ++i) {
    ASSERT_TRUE(std::isfinite(disp.as<float>()[i]));
    sum_abs += std::abs(disp.as<float>()[i]);
  }
  EXPECT_GT(sum_abs, 0.0);

  const NpyArray pc = read_npy(golden("pc_current.npy"));
  EXPECT_EQ(pc.dtype, DType::kFloat32);
  ASSERT_EQ(pc.shape.size(), 2u);
  EXPECT_EQ(pc.shape[1], 3);
  // Points lie inside the loss grid's extents.
  for (std::int64_t i = 0; i < pc.shape[0]; ++i) {
    EXPECT_LT(std::abs(pc.as<float>()[3 * i]), 32.0f);
    EXPECT_LT(std::abs(pc.as<float>()[3 * i + 1]), 32.0f);
  }

  const NpyArray labels = read_npy(golden("point_labels.npy"));
  EXPECT_EQ(labels.dtype, DType::kUInt8);
  EXPECT_EQ(labels.shape, (std::vector<std::int64_t>{pc.shape[0]}));
  for (std::int64_t i = 0; i < labels.numel(); ++i) {
    EXPECT_GE(labels.as<std::uint8_t>()[i], 1);
    EXPECT_LE(labels.as<std::uint8_t>()[i], 3);
  }

  EXPECT_EQ(read_npy(golden("eval_gt_disp.npy")).shape, (std::vector<std::int64_t>{20, 64, 64, 2}));
  EXPECT_EQ(read_npy(golden("eval_cat_map.npy")).shape, (std::vector<std::int64_t>{64, 64, 5}));
  EXPECT_EQ(read_npy(golden("non_empty_map.npy")).shape, (std::vector<std::int64_t>{256, 256}));
}

TEST(Npy, RejectsWhatItCannotRead) {
  NpyArray a = NpyArray::zeros(DType::kFloat32, {2, 3});
  const std::string good = serialize_npy(a);
  EXPECT_EQ(error_of("hello"), "x.npy: not a supported .npy file: missing \\x93NUMPY magic");
  EXPECT_NE(error_of(good.substr(0, good.size() - 4)).find("data size 20 bytes does not match shape (2, 3)"),
            std::string::npos);
  EXPECT_NE(error_of(good + "xx").find("does not match"), std::string::npos);
  EXPECT_NE(error_of(good.substr(0, 40)).find("truncated header"), std::string::npos);

  auto with_header = [&](std::string h) {
    std::string s = good;
    const std::string from = "{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3), }";
    s.replace(s.find(from), from.size(), h.append(from.size() - h.size(), ' '));
    return s;
  };
  EXPECT_NE(error_of(with_header("{'descr': '>f4', 'fortran_order': False, 'shape': (2, 3), }")).find("big-endian"),
            std::string::npos);
  EXPECT_NE(error_of(with_header("{'descr': '<f4', 'fortran_order': True, 'shape': (2, 3), }")).find("Fortran"),
            std::string::npos);
  EXPECT_NE(error_of(with_header("{'descr': '<c8', 'fortran_order': False, 'shape': (2, 3), }")).find("dtype '<c8'"),
            std::string::npos);
  EXPECT_NE(error_of(with_header("{'descr': '|O', 'fortran_order': False, 'shape': (2, 3), }")).find("dtype '|O'"),
            std::string::npos);
  EXPECT_NE(error_of(with_header("{'descr': '<f4', 'shape': (2, 3), }")).find("lacks"), std::string::npos);

  std::string v9 = good;
  v9[6] = 9;
  EXPECT_NE(error_of(v9).find("format version 9"), std::string::npos);

  NpyArray b = NpyArray::zeros(DType::kBool, {2});
  std::string bad_bool = serialize_npy(b);
  bad_bool.back() = 7;
  EXPECT_NE(error_of(bad_bool).find("bool array"), std::string::npos);
}

// Found by fuzz_npy: a shape whose byte count exceeds 2^64 was cast to an integer for the message
// (undefined behaviour); it is printed as a real number.
TEST(Npy, AShapeLargerThanAnyFileIsAClearError) {
  std::string header = "{'descr': '<f8', 'fortran_order': False, 'shape': (50, 777777777777769, 66, 6), }";
  header += std::string(63 - (10 + header.size()) % 64, ' ') + "\n";
  std::string bytes = std::string("\x93NUMPY\x01\x00", 8) + char(header.size() & 0xff) + char(header.size() >> 8) + header + "12345678";
  const std::string err = error_of(bytes);
  EXPECT_NE(err.find("data size 8 bytes does not match shape (50, 777777777777769, 66, 6) of float64 (1231999999"), std::string::npos)
      << err;
}

TEST(Npy, ReadErrorsNameThePath) {
  TempDir d;
  try {
    read_npy(d / "missing.npy");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.npy: no such file"), std::string::npos);
  }
  d.write("bad.npy", "junk");
  try {
    read_npy(d / "bad.npy");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.npy: not a supported .npy file"), std::string::npos);
  }
}

TEST(Npy, ReadsVersion2Headers) {
  NpyArray a = NpyArray::from<std::int32_t>(DType::kInt32, {3}, {1, -2, 3});
  std::string v1 = serialize_npy(a);
  const std::uint16_t hl = std::uint16_t(std::uint8_t(v1[8]) | (std::uint8_t(v1[9]) << 8));
  std::string header = v1.substr(10, hl);
  std::string v2("\x93NUMPY\x02\x00", 8);
  const std::uint32_t len = std::uint32_t(header.size());
  for (int k = 0; k < 4; ++k) v2 += char((len >> (8 * k)) & 0xFF);
  v2 += header + v1.substr(10 + hl);
  const NpyArray b = parse_npy(v2, "v2.npy");
  EXPECT_EQ(b.as<std::int32_t>()[1], -2);
}
