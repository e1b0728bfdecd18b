#include "loss/seg_loss.hpp"

#include <torch/torch.h>

#include "core/error.hpp"
#include "loss/motion_loss.hpp"

namespace motionlab::loss {

torch::Tensor fgbg_seg_loss(const torch::Tensor& logits, const std::vector<SegLossSample>& batch, double alpha_bg,
                            const data::BevGrid& grid) {
  check_bev_prediction(logits, batch.size(), grid, "seg loss: logits");
  const std::int64_t hw = logits.size(2) * logits.size(3);
  torch::Tensor total = (logits * 0).sum();
  for (std::size_t b = 0; b < batch.size(); ++b) {
    const SegLossSample& s = batch[b];
    if (s.weight == 0.0 || !s.points.defined() || s.points.numel() == 0) continue;
    const torch::Tensor labels = s.labels.to(torch::kUInt8).reshape({-1});
    if (labels.size(0) != s.points.size(0))
      throw InputError("seg loss: " + std::to_string(labels.size(0)) + " labels for " +
                       std::to_string(s.points.size(0)) + " points");
    if ((labels < kLabelBg).any().item<bool>() || (labels > kLabelNone).any().item<bool>())
      throw InputError("seg loss: labels must be 1 (BG), 2 (FG) or 3 (unannotated)");
    const torch::Tensor annotated = labels != kLabelNone;
    const std::int64_t n = annotated.sum().item<std::int64_t>();
    if (n == 0) continue;
    const torch::Tensor cells = cell_index(s.points, grid).index({annotated}).to(logits.device());
    const torch::Tensor lab = labels.index({annotated}).to(logits.device());
    const torch::Tensor point_logits = logits[std::int64_t(b)].reshape({2, hw}).index_select(1, cells).t();  // (n, 2)
    const torch::Tensor target = (lab == kLabelFg).to(torch::kInt64);                                   // 1 = FG
    const torch::Tensor ce = -torch::log_softmax(point_logits, 1).gather(1, target.unsqueeze(1)).squeeze(1);
    const torch::Tensor alpha = torch::where(lab == kLabelFg, torch::ones_like(ce), torch::full_like(ce, alpha_bg));
    total = total + s.weight * (alpha * ce).sum() / (double(n) + 1e-6);
  }
  return total / double(batch.size());
}

}  // namespace motionlab::loss
