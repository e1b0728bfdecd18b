// Nearest-neighbour search against a brute-force oracle: random clouds, duplicates, empty and one-point
// clouds, kNN order, and thread-count independence.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <numeric>
#include <random>

#include "loss/nn.hpp"

using motionlab::loss::nearest_brute_force;
using motionlab::loss::PointIndex;

namespace {
std::vector<float> cloud(std::size_t n, std::mt19937& rng, float extent = 20.f) {
  std::uniform_real_distribution<float> u(-extent, extent);
  std::vector<float> p(3 * n);
  for (auto& v : p) v = u(rng);
  return p;
}
}  // namespace

TEST(NearestNeighbour, MatchesBruteForceOnRandomClouds) {
  std::mt19937 rng(1);
  for (std::size_t n : {1u, 2u, 17u, 500u, 3000u}) {
    const auto pts = cloud(n, rng), q = cloud(4000, rng, 25.f);
    PointIndex index(pts.data(), n);
    std::vector<std::int64_t> a(4000), b(4000);
    std::vector<double> da(4000), db(4000);
    index.nearest(q.data(), 4000, a.data(), da.data(), 2);
    nearest_brute_force(pts.data(), n, q.data(), 4000, b.data(), db.data());
    EXPECT_EQ(a, b) << n;
    EXPECT_EQ(da, db) << n;
  }
}

TEST(NearestNeighbour, DuplicatesResolveToTheLowestIndex) {
  std::mt19937 rng(2);
  auto base = cloud(200, rng);
  std::vector<float> pts;
  for (int rep = 0; rep < 3; ++rep) pts.insert(pts.end(), base.begin(), base.end());  // every point 3 times
  PointIndex index(pts.data(), 600);
  std::vector<std::int64_t> a(200), b(200);
  index.nearest(base.data(), 200, a.data(), nullptr, 1);
  nearest_brute_force(pts.data(), 600, base.data(), 200, b.data(), nullptr);
  EXPECT_EQ(a, b);
  for (std::size_t i = 0; i < 200; ++i) EXPECT_EQ(a[i], std::int64_t(i));
}

TEST(NearestNeighbour, EmptyIndexGivesMinusOne) {
  PointIndex index(nullptr, 0);
  const float q[3] = {1, 2, 3};
  std::int64_t i = 7;
  double d = 0;
  index.nearest(q, 1, &i, &d, 1);
  EXPECT_EQ(i, -1);
  EXPECT_TRUE(std::isinf(d));
  std::int64_t k[2];
  index.knn(q, 1, 2, k, nullptr, 1);
  EXPECT_EQ(k[0], -1);
  EXPECT_EQ(k[1], -1);
}

TEST(NearestNeighbour, KnnIsSortedAndMatchesFullSort) {
  std::mt19937 rng(3);
  const std::size_t n = 300, m = 50;
  const int k = 9;
  const auto pts = cloud(n, rng), q = cloud(m, rng);
  PointIndex index(pts.data(), n);
  std::vector<std::int64_t> idx(m * k);
  std::vector<double> d2(m * k);
  index.knn(q.data(), m, k, idx.data(), d2.data(), 2);
  for (std::size_t i = 0; i < m; ++i) {
    std::vector<std::pair<double, std::int64_t>> all;
    for (std::size_t j = 0; j < n; ++j) {
      double d = 0;
      for (int c = 0; c < 3; ++c) d += std::pow(double(q[3 * i + c]) - double(pts[3 * j + c]), 2);
      all.emplace_back(d, std::int64_t(j));
    }
    std::sort(all.begin(), all.end());
    for (int j = 0; j < k; ++j) {
      EXPECT_EQ(idx[i * k + j], all[j].second);
      EXPECT_EQ(d2[i * k + j], all[j].first);
    }
  }
  // Fewer points than k: padded with -1.
  PointIndex small(pts.data(), 3);
  index = std::move(small);
  index.knn(q.data(), 1, 5, idx.data(), d2.data(), 1);
  EXPECT_GE(idx[2], 0);
  EXPECT_EQ(idx[3], -1);
  EXPECT_EQ(idx[4], -1);
}

TEST(NearestNeighbour, ThreadCountDoesNotChangeResults) {
  std::mt19937 rng(4);
  const auto pts = cloud(5000, rng), q = cloud(20000, rng);
  PointIndex index(pts.data(), 5000);
  std::vector<std::int64_t> a(20000), b(20000);
  index.nearest(q.data(), 20000, a.data(), nullptr, 1);
  index.nearest(q.data(), 20000, b.data(), nullptr, 4);
  EXPECT_EQ(a, b);
}
