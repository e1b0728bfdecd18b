// The pieces every method's supervision is built from: the partial labels of a keyframe, point subsets
// as tensors, the seeded caps, and the FG/BG segmentation sample (shared by PreSegNet and the motion
// stage's L_cls).
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <vector>

#include "data/sample_record.hpp"
#include "loss/seg_loss.hpp"
#include "train/context.hpp"

namespace motionlab::train {

// Label code of point i of a frame under the partial annotation: 1 BG, 2 FG, 3 unannotated.
std::uint8_t partial_label(const Context& c, const data::SampleFrame& f, std::size_t i);

// Indices of the set entries of a mask.
std::vector<std::uint32_t> indices_of(const std::vector<std::uint8_t>& mask);

// (n, 3) float32 of the frame's points at idx.
torch::Tensor points_tensor(const data::SampleFrame& f, const std::vector<std::uint32_t>& idx);

// A seeded uniform subset of at most `cap` indices, in increasing order (idx unchanged when it fits).
std::vector<std::uint32_t> cap_indices(std::vector<std::uint32_t> idx, int cap, std::uint64_t seed);

// The FG/BG loss sample of a frame: at most `cap` of its points (seeded), their partial labels, omega.
loss::SegLossSample seg_sample(const Context& c, const data::SampleFrame& f, int cap, std::uint64_t seed, double weight);

}  // namespace motionlab::train
