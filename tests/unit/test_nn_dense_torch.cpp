// The dense (brute-force, device-side) neighbour search against the float64 brute-force oracle and the
// KD-tree: the chosen neighbours, their distances, the lowest-index tie rule, chunking, kNN order and padding.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <random>

#include "core/error.hpp"
#include "loss/nn.hpp"
#include "loss/nn_dense.hpp"

using namespace motionlab::loss;

namespace {

torch::Tensor cloud(std::int64_t n, std::mt19937& rng, float extent) {
  std::uniform_real_distribution<float> u(-extent, extent);
  torch::Tensor t = torch::empty({n, 3}, torch::kFloat32);
  float* p = t.data_ptr<float>();
  for (std::int64_t i = 0; i < 3 * n; ++i) p[i] = u(rng);
  return t;
}

double d2_exact(const torch::Tensor& a, std::int64_t i, const torch::Tensor& b, std::int64_t j) {
  double s = 0;
  const float* pa = a.data_ptr<float>();
  const float* pb = b.data_ptr<float>();
  for (int k = 0; k < 3; ++k) {
    const double d = double(pa[3 * i + k]) - double(pb[3 * j + k]);
    s += d * d;
  }
  return s;
}

}  // namespace

// On random clouds the neighbours are those of the float64 oracle; where one differs, its exact distance
// equals the oracle's to float32 precision (two candidates whose float32 distances round alike).
TEST(DenseNeighbours, NearestMatchesTheFloat64OracleUpToFloat32Ties) {
  std::mt19937 rng(3);
  for (std::int64_t n : {1, 2, 17, 500, 3000}) {
    const torch::Tensor p = cloud(n, rng, 20.f), q = cloud(2000, rng, 25.f);
    std::vector<std::int64_t> want(2000);
    std::vector<double> want_d2(2000);
    nearest_brute_force(p.data_ptr<float>(), std::size_t(n), q.data_ptr<float>(), 2000, want.data(), want_d2.data());
    // A small block forces many chunks (and chunks of one row when n is large).
    for (std::int64_t block : {kDenseBlockElems, std::int64_t(3 * n * 7), std::int64_t(1)}) {
      if (block == 1 && n > 500) continue;  // one row per chunk: the slowest case, on the small clouds
      auto [idx, d2] = nearest_dense(p, q, block);
      ASSERT_EQ(idx.scalar_type(), torch::kInt64);
      const auto ia = idx.accessor<std::int64_t, 1>();
      const auto da = d2.accessor<double, 1>();
      int differ = 0;
      for (std::int64_t i = 0; i < 2000; ++i) {
        const std::int64_t got = ia[i];
        EXPECT_NEAR(da[i], want_d2[std::size_t(i)], 1e-6 * std::max(1.0, want_d2[std::size_t(i)])) << n << " " << i;
        if (got != want[std::size_t(i)]) {
          ++differ;
          EXPECT_NEAR(d2_exact(q, i, p, got), want_d2[std::size_t(i)], 1e-6 * std::max(1.0, want_d2[std::size_t(i)]));
        }
      }
      EXPECT_LE(differ, 2) << n << " block " << block;  // float32 near-ties are rare on these clouds
    }
  }
}

TEST(DenseNeighbours, DuplicatesGoToTheLowestIndexAndAnEmptyCloudToMinusOne) {
  std::mt19937 rng(4);
  const torch::Tensor base = cloud(50, rng, 10.f);
  const torch::Tensor p = torch::cat({base, base, base});  // every point three times
  auto [idx, d2] = nearest_dense(p, base);
  EXPECT_TRUE(torch::equal(idx, torch::arange(50, torch::kInt64)));
  EXPECT_EQ(d2.max().item<double>(), 0.0);
  auto [e, ed] = nearest_dense(torch::empty({0, 3}), base);
  EXPECT_EQ(e.min().item<std::int64_t>(), -1);
  EXPECT_TRUE(std::isinf(ed[0].item<double>()));
  EXPECT_THROW(nearest_dense(torch::zeros({4, 2}), base), motionlab::InputError);
  EXPECT_THROW(nearest_dense(p.to(torch::kFloat64), base), motionlab::InputError);
}

// kNN: the KD-tree's k nearest (ascending, ties by index), padded with -1 / +inf when the cloud is smaller.
TEST(DenseNeighbours, KnnMatchesTheKdTreeAndPads) {
  std::mt19937 rng(5);
  const torch::Tensor p = cloud(800, rng, 15.f);
  const torch::Tensor pd = torch::cat({p, p});  // duplicates: ties by index
  PointIndex index(pd.data_ptr<float>(), std::size_t(pd.size(0)));
  const std::int64_t m = 300, k = 9;
  const torch::Tensor q = p.slice(0, 0, m).contiguous();
  std::vector<std::int64_t> want(std::size_t(m * k));
  std::vector<double> want_d2(std::size_t(m * k));
  index.knn(q.data_ptr<float>(), std::size_t(m), int(k), want.data(), want_d2.data(), 1);
  auto [idx, d2] = knn_dense(pd, q, k, 3 * 1600 * 5);
  int differ = 0;
  for (std::int64_t i = 0; i < m; ++i)
    for (std::int64_t j = 0; j < k; ++j) {
      const std::size_t w = std::size_t(i * k + j);
      EXPECT_NEAR(d2[i][j].item<double>(), want_d2[w], 1e-5 * std::max(1.0, want_d2[w]));
      differ += idx[i][j].item<std::int64_t>() != want[w];
      if (j > 0) {
        EXPECT_LE(d2[i][j - 1].item<double>(), d2[i][j].item<double>());
      }
    }
  EXPECT_LE(differ, 2);
  // The point itself and its duplicate come first, in index order.
  for (std::int64_t i = 0; i < m; ++i) {
    EXPECT_EQ(idx[i][0].item<std::int64_t>(), i);
    EXPECT_EQ(idx[i][1].item<std::int64_t>(), i + 800);
  }
  auto [small, sd] = knn_dense(p.slice(0, 0, 3), q.slice(0, 0, 4), 5);
  EXPECT_EQ(small.size(1), 5);
  EXPECT_EQ(small[0][3].item<std::int64_t>(), -1);
  EXPECT_TRUE(std::isinf(sd[2][4].item<double>()));
  EXPECT_GE(small[1][2].item<std::int64_t>(), 0);
}
