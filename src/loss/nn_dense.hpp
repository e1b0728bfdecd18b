// Exact nearest neighbours by brute force on the tensors' own device (the GPU path of the losses, where a
// KD-tree would send every batch back to the host). Queries go in chunks so that one chunk's block of
// squared distances stays under `block_elems` floats; a distance is sum((q - p)^2) in float32 (no
// |q|^2 + |p|^2 - 2 q.p expansion, which cancels), ties go to the lowest index as in PointIndex. Against the
// float64 KD-tree the chosen neighbour differs only where two candidates' float32 distances round to the
// same value; its distance then equals the true nearest distance to float32 precision (tests/unit/test_nn_dense).
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <utility>

namespace motionlab::loss {

constexpr std::int64_t kDenseBlockElems = std::int64_t(1) << 26;  // 256 MiB of float32 distances per chunk

// points (n, 3), queries (m, 3), float32, same device. Returns (index int64 (m), d2 float64 (m)) on that
// device; index -1 and d2 +inf when there are no points.
std::pair<torch::Tensor, torch::Tensor> nearest_dense(const torch::Tensor& points, const torch::Tensor& queries,
                                                      std::int64_t block_elems = kDenseBlockElems);

// The k nearest of each query, ascending distance, ties by index; (m, k) index / d2, rows padded with -1 /
// +inf when n < k.
std::pair<torch::Tensor, torch::Tensor> knn_dense(const torch::Tensor& points, const torch::Tensor& queries, std::int64_t k,
                                                  std::int64_t block_elems = kDenseBlockElems);

}  // namespace motionlab::loss
