// A training or evaluation sample read from the cache: the typed record, its input BEV tensor and, for
// evaluation and full supervision, its GT motion as dense (H, W) maps.
#pragma once

#include <torch/types.h>

#include <vector>

#include "data/prepare.hpp"
#include "data/sample_record.hpp"

namespace motionlab::train {

struct Context;

// GT motion of one sample on the dense grid (row-major, as eval::EvalSample takes it).
struct DenseGt {
  int steps = 0;
  std::vector<float> disp;       // (S, H, W, 2)
  std::vector<float> valid;      // (S, H, W)
  std::vector<float> category;   // (H, W, 5); empty cells all zero
  std::vector<float> non_empty;  // (H, W)
};

struct Sample {
  data::CacheEntry entry;
  data::SampleRecord record;
  torch::Tensor bev;  // (T, H, W, C) occupancy of the input frames
  DenseGt gt;         // filled when loaded with_gt
  const data::SampleFrame& frame(int k) const { return record.frames[std::size_t(k)]; }
};

Sample load_sample(const Context& c, const data::CacheEntry& e, bool with_gt);

// The dense GT of a record's cell list (the record must hold the GT motion).
DenseGt dense_gt(const data::SampleGt& gt, std::int64_t H, std::int64_t W);

// (1, H, W, C) occupancy of a point set (N x 3) on the grid: PreSegNet's single-frame input.
torch::Tensor occupancy_tensor(const std::vector<float>& xyz, const data::BevGrid& grid);

// (H, W) 1 at the cells of a record's non-empty cell list.
torch::Tensor non_empty_tensor(const data::SampleGt& gt, std::int64_t H, std::int64_t W);

}  // namespace motionlab::train
