#include "loss/nn_dense.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <limits>

#include "core/error.hpp"

namespace motionlab::loss {

namespace {

void check(const torch::Tensor& t, const char* what) {
  if (t.dim() != 2 || t.size(1) != 3) throw InputError(std::string("dense neighbours: ") + what + " must be (N, 3), got " + c10::str(t.sizes()));
  if (t.scalar_type() != torch::kFloat32) throw InputError(std::string("dense neighbours: ") + what + " must be float32");
}

// Rows of queries per chunk: the (rows, n) distance block within the budget, at least one row.
std::int64_t rows_per_chunk(std::int64_t n, std::int64_t block_elems) {
  return std::max<std::int64_t>(1, block_elems / std::max<std::int64_t>(1, 3 * n));
}

torch::Tensor squared_distances(const torch::Tensor& q, const torch::Tensor& p) {
  return (q.unsqueeze(1) - p.unsqueeze(0)).pow(2).sum(2);  // (rows, n), float32
}

}  // namespace

std::pair<torch::Tensor, torch::Tensor> nearest_dense(const torch::Tensor& points, const torch::Tensor& queries,
                                                      std::int64_t block_elems) {
  check(points, "points");
  check(queries, "queries");
  torch::NoGradGuard ng;
  const std::int64_t n = points.size(0), m = queries.size(0);
  const auto dev = queries.device();
  if (n == 0)
    return {torch::full({m}, -1, torch::dtype(torch::kInt64).device(dev)),
            torch::full({m}, std::numeric_limits<double>::infinity(), torch::dtype(torch::kFloat64).device(dev))};
  const torch::Tensor p = points.contiguous();
  torch::Tensor index = torch::empty({m}, torch::dtype(torch::kInt64).device(dev));
  torch::Tensor d2 = torch::empty({m}, torch::dtype(torch::kFloat64).device(dev));
  const std::int64_t rows = rows_per_chunk(n, block_elems);
  for (std::int64_t s = 0; s < m; s += rows) {
    const std::int64_t e = std::min(m, s + rows);
    // min over a dimension returns the first minimal index: the lowest-index tie rule.
    auto [v, i] = squared_distances(queries.slice(0, s, e), p).min(1);
    index.slice(0, s, e).copy_(i);
    d2.slice(0, s, e).copy_(v.to(torch::kFloat64));
  }
  return {index, d2};
}

std::pair<torch::Tensor, torch::Tensor> knn_dense(const torch::Tensor& points, const torch::Tensor& queries, std::int64_t k,
                                                  std::int64_t block_elems) {
  check(points, "points");
  check(queries, "queries");
  if (k < 1) throw InputError("dense neighbours: k must be at least 1");
  torch::NoGradGuard ng;
  const std::int64_t n = points.size(0), m = queries.size(0), kk = std::min(k, n);
  const auto dev = queries.device();
  torch::Tensor index = torch::full({m, k}, -1, torch::dtype(torch::kInt64).device(dev));
  torch::Tensor d2 = torch::full({m, k}, std::numeric_limits<double>::infinity(), torch::dtype(torch::kFloat64).device(dev));
  if (kk == 0) return {index, d2};
  const torch::Tensor p = points.contiguous();
  const std::int64_t rows = rows_per_chunk(n, block_elems);
  for (std::int64_t s = 0; s < m; s += rows) {
    const std::int64_t e = std::min(m, s + rows);
    // A stable ascending sort keeps equal distances in index order; the first k are the k nearest.
    auto [v, i] = torch::sort(squared_distances(queries.slice(0, s, e), p), /*stable=*/true, /*dim=*/1, /*descending=*/false);
    index.slice(0, s, e).slice(1, 0, kk).copy_(i.slice(1, 0, kk));
    d2.slice(0, s, e).slice(1, 0, kk).copy_(v.slice(1, 0, kk).to(torch::kFloat64));
  }
  return {index, d2};
}

}  // namespace motionlab::loss
