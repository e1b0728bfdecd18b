#include "train/supervision.hpp"

#include <torch/torch.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "data/labels.hpp"

namespace motionlab::train {

std::uint8_t partial_label(const Context& c, const data::SampleFrame& f, std::size_t i) {
  if (!f.labelled || f.fgbg[i] == 0 || !c.annotated.count(f.token)) return data::kUnannotated;
  const std::size_t k = data::annotated_count(std::size_t(f.n_raw), c.cfg.data.annotation_ratio);
  return f.rank[i] < k ? f.fgbg[i] : data::kUnannotated;
}

std::vector<std::uint32_t> indices_of(const std::vector<std::uint8_t>& mask) {
  std::vector<std::uint32_t> idx;
  for (std::size_t i = 0; i < mask.size(); ++i)
    if (mask[i]) idx.push_back(std::uint32_t(i));
  return idx;
}

torch::Tensor points_tensor(const data::SampleFrame& f, const std::vector<std::uint32_t>& idx) {
  auto t = torch::empty({std::int64_t(idx.size()), 3}, torch::kFloat32);
  float* p = t.data_ptr<float>();
  for (std::size_t k = 0; k < idx.size(); ++k) std::copy_n(&f.xyz[3 * idx[k]], 3, p + 3 * k);
  return t;
}

std::vector<std::uint32_t> cap_indices(std::vector<std::uint32_t> idx, int cap, std::uint64_t seed) {
  if (int(idx.size()) <= cap) return idx;
  std::mt19937_64 rng(seed);
  for (std::size_t i = 0; i < std::size_t(cap); ++i) {
    std::uniform_int_distribution<std::size_t> d(i, idx.size() - 1);
    std::swap(idx[i], idx[d(rng)]);
  }
  idx.resize(std::size_t(cap));
  std::sort(idx.begin(), idx.end());
  return idx;
}

loss::SegLossSample seg_sample(const Context& c, const data::SampleFrame& f, int cap, std::uint64_t seed, double weight) {
  std::vector<std::uint32_t> idx(f.size());
  std::iota(idx.begin(), idx.end(), 0u);
  idx = cap_indices(idx, cap, seed);
  loss::SegLossSample ss;
  ss.points = points_tensor(f, idx);
  ss.labels = torch::empty({std::int64_t(idx.size())}, torch::kUInt8);
  auto* lp = ss.labels.data_ptr<std::uint8_t>();
  for (std::size_t q = 0; q < idx.size(); ++q) lp[q] = partial_label(c, f, idx[q]);
  ss.weight = weight;
  return ss;
}

}  // namespace motionlab::train
