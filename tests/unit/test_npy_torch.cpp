#include <gtest/gtest.h>
#include <torch/torch.h>

#include "core/npy_torch.hpp"
#include "support/testing.hpp"

using namespace motionlab;

TEST(NpyTorch, TensorRoundTripKeepsDtypeShapeValues) {
  test::TempDir d;
  torch::manual_seed(0);
  for (auto dt : {torch::kFloat32, torch::kFloat64, torch::kInt32, torch::kInt64, torch::kUInt8, torch::kBool}) {
    torch::Tensor t = (torch::rand({3, 4, 5}) * 100).to(dt);
    write_npy_tensor(d / "t.npy", t.transpose(0, 2));  // non-contiguous input is written in C order
    torch::Tensor back = read_npy_tensor(d / "t.npy");
    EXPECT_EQ(back.scalar_type(), dt);
    EXPECT_TRUE(torch::equal(back, t.transpose(0, 2).contiguous()));
  }
}

TEST(NpyTorch, GoldenGradientIsReadable) {
  torch::Tensor g = read_npy_tensor(test::data_path("golden/reference-seed0/ccd_reweight_grad.npy"));
  EXPECT_EQ(g.sizes(), torch::IntArrayRef({2, 256, 256}));
  EXPECT_GT(g.abs().sum().item<double>(), 0.0);
}

TEST(NpyTorch, BFloat16IsWrittenAsFloat32) {
  test::TempDir d;
  write_npy_tensor(d / "b.npy", torch::ones({2}, torch::kBFloat16));
  EXPECT_EQ(read_npy(d / "b.npy").dtype, DType::kFloat32);
}
