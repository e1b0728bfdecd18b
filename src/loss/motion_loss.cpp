#include "loss/motion_loss.hpp"

#include <torch/torch.h>

#include <cmath>

#include "core/error.hpp"
#include "loss/nn.hpp"
#include "loss/nn_dense.hpp"

namespace motionlab::loss {

namespace {

torch::Tensor as_points(const torch::Tensor& t, const char* name) {
  if (!t.defined() || t.numel() == 0) return torch::zeros({0, 3});
  if (t.dim() != 2 || t.size(1) != 3)
    throw InputError(std::string("motion loss: ") + name + " must be (N, 3), got " + c10::str(t.sizes()));
  torch::Tensor p = t.detach().to(torch::kFloat32).contiguous();
  if (!torch::isfinite(p).all().item<bool>())
    throw InputError(std::string("motion loss: ") + name + " holds non-finite coordinates");
  return p;
}

bool empty(const torch::Tensor& t) { return !t.defined() || t.size(0) == 0; }

torch::Tensor weighted_mean(const torch::Tensor& values, const torch::Tensor& weights) {
  if (!weights.defined()) return values.mean();
  return (weights * values).sum() / weights.sum();
}

// One Chamfer term between the warped current points (with grad) and a target frame (constant), given
// both neighbour lists. Returns {source part, target part}.
std::pair<torch::Tensor, torch::Tensor> chamfer_term(const torch::Tensor& warped, const torch::Tensor& target,
                                                     const torch::Tensor& idx_src_to_tgt,
                                                     const torch::Tensor& idx_tgt_to_src, const torch::Tensor& w0,
                                                     const PenaltyOptions& pen) {
  const torch::Tensor r_src = warped - target.index_select(0, idx_src_to_tgt);
  const torch::Tensor src = weighted_mean(apply_penalty(r_src, pen), w0);
  const torch::Tensor r_tgt = target - warped.index_select(0, idx_tgt_to_src);
  const torch::Tensor w_tgt = w0.defined() ? w0.index_select(0, idx_tgt_to_src) : torch::Tensor();
  const torch::Tensor tgt = weighted_mean(apply_penalty(r_tgt, pen), w_tgt);
  return {src, tgt};
}

// Neighbour lists of the smoothness term from a kNN query of the points against themselves with k + 1
// results: (N, k) indices and a validity mask, the point itself removed.
std::pair<torch::Tensor, torch::Tensor> smooth_neighbours(const torch::Tensor& knn_idx, const torch::Tensor& knn_d2,
                                                          const MotionLossOptions& o) {
  const std::int64_t n = knn_idx.size(0), query_k = knn_idx.size(1);
  const int k = o.smooth_k;
  torch::Tensor nbr = torch::zeros({n, k}, torch::kInt64);
  torch::Tensor mask = torch::zeros({n, k}, torch::kFloat32);
  auto na = nbr.accessor<std::int64_t, 2>();
  auto ma = mask.accessor<float, 2>();
  auto ia = knn_idx.accessor<std::int64_t, 2>();
  auto da = knn_d2.accessor<double, 2>();
  const double r2 = o.smooth_radius * o.smooth_radius;
  for (std::int64_t i = 0; i < n; ++i) {
    int filled = 0;
    bool self_skipped = false;
    for (std::int64_t j = 0; j < query_k && filled < k; ++j) {
      const std::int64_t c = ia[i][j];
      if (c < 0) break;
      if (c == i && !self_skipped) {
        self_skipped = true;
        continue;
      }
      if (o.smooth_radius > 0 && da[i][j] > r2) break;
      na[i][filled] = c;
      ma[i][filled] = 1.0f;
      ++filled;
    }
    // With exact duplicates the point itself may rank beyond the k + 1 returned; a duplicate then stands
    // in for it, which is the same position.
  }
  return {nbr, mask};
}

// The same lists from a device-side kNN (k + 1 columns kept, the unused ones masked): the first entry that
// is the point itself dropped, padding (-1) and points beyond the radius masked, at most k kept in order.
// Equal to smooth_neighbours: ascending distances make its early exits plain masks.
std::pair<torch::Tensor, torch::Tensor> smooth_neighbours_dense(const torch::Tensor& knn_idx, const torch::Tensor& knn_d2,
                                                                const MotionLossOptions& o) {
  const std::int64_t n = knn_idx.size(0);
  const torch::Tensor rows = torch::arange(n, knn_idx.options()).unsqueeze(1);
  const torch::Tensor is_self = knn_idx == rows;
  const torch::Tensor first_self = is_self & (is_self.cumsum(1) == 1);
  torch::Tensor keep = (knn_idx >= 0) & ~first_self;
  if (o.smooth_radius > 0) keep = keep & (knn_d2 <= o.smooth_radius * o.smooth_radius);
  keep = keep & (keep.cumsum(1) <= o.smooth_k);
  return {torch::where(keep, knn_idx, torch::zeros_like(knn_idx)), keep.to(torch::kFloat32)};
}

torch::Tensor smoothness(const torch::Tensor& motion, const torch::Tensor& nbr, const torch::Tensor& mask) {
  const std::int64_t n = motion.size(0), k = nbr.size(1);
  const torch::Tensor f_nbr = motion.index_select(0, nbr.reshape({-1})).reshape({n, k, 3});
  const torch::Tensor l1 = (motion.unsqueeze(1) - f_nbr).abs().sum(2) * mask;  // (N, k)
  const torch::Tensor count = mask.sum(1);
  const torch::Tensor has = count > 0;
  if (!has.any().item<bool>()) return torch::Tensor();
  const torch::Tensor per_point = l1.sum(1).index({has}) / count.index({has});
  return per_point.mean();
}

std::vector<std::uint8_t> cell_mask(const torch::Tensor& points, const data::BevGrid& grid) {
  const std::int64_t w = grid.size_y();
  std::vector<std::uint8_t> mask(std::size_t(grid.size_x() * w), 0);
  auto a = points.accessor<float, 2>();
  for (std::int64_t i = 0; i < points.size(0); ++i)
    mask[std::size_t(grid.cell_x(a[i][0]) * w + grid.cell_y(a[i][1]))] = 1;
  return mask;
}

}  // namespace

torch::Tensor cell_index(const torch::Tensor& points, const data::BevGrid& grid) {
  const torch::Tensor p = points.detach().to(torch::kCPU, torch::kFloat32).contiguous();
  torch::Tensor out = torch::empty({p.size(0)}, torch::kInt64);
  auto a = p.accessor<float, 2>();
  auto o = out.accessor<std::int64_t, 1>();
  const std::int64_t w = grid.size_y();
  for (std::int64_t i = 0; i < p.size(0); ++i) o[i] = grid.cell_x(a[i][0]) * w + grid.cell_y(a[i][1]);
  return out;
}

torch::Tensor point_motion(const torch::Tensor& disp_sample, const torch::Tensor& points, const data::BevGrid& grid) {
  const std::int64_t h = disp_sample.size(1), w = disp_sample.size(2);
  const torch::Tensor flat = cell_index(points, grid).to(disp_sample.device());
  const torch::Tensor d2 = disp_sample.reshape({2, h * w}).index_select(1, flat).t();  // (N, 2)
  return torch::cat({d2, torch::zeros({d2.size(0), 1}, d2.options())}, 1);
}

void check_bev_prediction(const torch::Tensor& t, std::size_t batch, const data::BevGrid& grid,
                          const std::string& what) {
  if (t.dim() != 4 || t.size(1) != 2) throw InputError(what + " must be (B, 2, H, W), got " + c10::str(t.sizes()));
  if (t.size(0) != std::int64_t(batch))
    throw InputError(what + ": " + std::to_string(batch) + " samples for a batch of " + std::to_string(t.size(0)));
  if (t.size(2) != grid.size_x() || t.size(3) != grid.size_y())
    throw InputError(what + ": grid " + std::to_string(t.size(2)) + "x" + std::to_string(t.size(3)) +
                     " does not match the configured grid " + std::to_string(grid.size_x()) + "x" +
                     std::to_string(grid.size_y()));
  if (!torch::isfinite(t.detach()).all().item<bool>()) throw InputError(what + " holds non-finite values");
}

LossResult motion_loss(const torch::Tensor& disp, const std::vector<MotionLossSample>& batch,
                       const MotionLossOptions& o, const data::BevGrid& grid, int epoch, int threads,
                       NeighbourSearch search, bool term_graphs) {
  auto term_value = [term_graphs](const torch::Tensor& t) { return term_graphs ? t : t.detach(); };
  check_bev_prediction(disp, batch.size(), grid, "motion loss: disp");
  const bool dense = search == NeighbourSearch::kDense || (search == NeighbourSearch::kAuto && !disp.is_cpu());
  const torch::Device dev = disp.device();
  penalties().get(o.penalty.name);  // unknown penalty -> clear error before any work

  const bool cvpr = o.combination == "cvpr_ccd";
  const bool weights_on = o.reweight && epoch > o.conf_warmup_epochs;
  PenaltyOptions penalty = o.penalty;
  if (epoch <= o.penalty_warmup_epochs) penalty = PenaltyOptions{"l1", 1.0, o.penalty.alpha};
  const bool need_past = o.past_term || o.reweight || cvpr;
  const bool smooth_on = o.smooth_weight > 0;
  const double inv_2theta2 = 1.0 / (2.0 * o.theta2);
  const auto i64 = torch::kInt64;

  // Pass 1: point sets, warped points and every neighbour query of the batch, run together.
  struct Work {
    bool valid = false;
    torch::Tensor cur_host;  // the current points on the host (cell indices)
    torch::Tensor past, cur, fut, motion, warped_f, warped_b, wf, wb;  // on disp's device; wf, wb: detached copies
    torch::Tensor idx_f, idx_tf, idx_b, idx_tb, knn_idx, knn_d2;
  };
  std::vector<Work> work(batch.size());
  NeighbourJobs jobs;
  LossResult res;
  for (std::size_t b = 0; b < batch.size(); ++b) {
    const MotionLossSample& s = batch[b];
    Work& w = work[b];
    w.past = as_points(s.past, "past points");
    w.cur = as_points(s.current, "current points");
    w.fut = as_points(s.future, "future points");
    w.valid = !empty(w.cur) && !empty(w.fut) && (!need_past || !empty(w.past));
    if (!w.valid) {
      ++res.skipped_samples;
      continue;
    }
    const std::int64_t n0 = w.cur.size(0);
    w.cur_host = w.cur;
    w.motion = point_motion(disp[std::int64_t(b)], w.cur, grid);
    if (dense) w.cur = w.cur.to(dev), w.fut = w.fut.to(dev), w.past = w.past.to(dev);  // all on disp's device
    w.warped_f = w.cur + w.motion;
    w.wf = w.warped_f.detach().to(torch::kFloat32).contiguous();
    if (!empty(w.past)) {
      w.warped_b = w.cur - w.motion;
      w.wb = w.warped_b.detach().to(torch::kFloat32).contiguous();
    }
    const std::int64_t qk = smooth_on && n0 > 1 ? std::min<std::int64_t>(o.smooth_k + 1, n0) : 0;
    if (dense) {  // the neighbours from the brute-force search on the device
      w.idx_f = nearest_dense(w.fut, w.wf).first;
      w.idx_tf = nearest_dense(w.wf, w.fut).first;
      if (!empty(w.past)) {
        w.idx_b = nearest_dense(w.past, w.wb).first;
        if (o.past_term) w.idx_tb = nearest_dense(w.wb, w.past).first;
      }
      if (qk > 0) std::tie(w.knn_idx, w.knn_d2) = knn_dense(w.cur, w.cur, qk);
      continue;
    }
    w.idx_f = torch::empty({n0}, i64);
    w.idx_tf = torch::empty({w.fut.size(0)}, i64);
    const int fut_ix = jobs.add_index(w.fut.data_ptr<float>(), std::size_t(w.fut.size(0)));
    const int wf_ix = jobs.add_index(w.wf.data_ptr<float>(), std::size_t(n0));
    jobs.add_nearest(fut_ix, w.wf.data_ptr<float>(), std::size_t(n0), w.idx_f.data_ptr<std::int64_t>());
    jobs.add_nearest(wf_ix, w.fut.data_ptr<float>(), std::size_t(w.fut.size(0)), w.idx_tf.data_ptr<std::int64_t>());
    if (!empty(w.past)) {
      w.idx_b = torch::empty({n0}, i64);
      const int past_ix = jobs.add_index(w.past.data_ptr<float>(), std::size_t(w.past.size(0)));
      jobs.add_nearest(past_ix, w.wb.data_ptr<float>(), std::size_t(n0), w.idx_b.data_ptr<std::int64_t>());
      if (o.past_term) {
        w.idx_tb = torch::empty({w.past.size(0)}, i64);
        const int wb_ix = jobs.add_index(w.wb.data_ptr<float>(), std::size_t(n0));
        jobs.add_nearest(wb_ix, w.past.data_ptr<float>(), std::size_t(w.past.size(0)),
                         w.idx_tb.data_ptr<std::int64_t>());
      }
    }
    if (qk > 0) {
      w.knn_idx = torch::empty({n0, qk}, i64);
      w.knn_d2 = torch::empty({n0, qk}, torch::kFloat64);
      const int cur_ix = jobs.add_index(w.cur.data_ptr<float>(), std::size_t(n0));
      jobs.add_knn(cur_ix, w.cur.data_ptr<float>(), std::size_t(n0), int(qk), w.knn_idx.data_ptr<std::int64_t>(),
                   w.knn_d2.data_ptr<double>());
    }
  }
  jobs.run(threads);

  // Pass 2: the terms, with autograd through the matched pairs only.
  std::vector<torch::Tensor> chamfer_f, chamfer_p, smooth, statics, sample_losses, lengths;
  for (std::size_t b = 0; b < batch.size(); ++b) {
    const MotionLossSample& s = batch[b];
    Work& w = work[b];
    const torch::Tensor d = disp[std::int64_t(b)];
    torch::Tensor fg;  // this sample's Chamfer (+ smooth) value
    if (w.valid) {
      torch::Tensor w0;
      if (weights_on && w.idx_b.defined()) {
        torch::NoGradGuard ng;
        const torch::Tensor yf = w.fut.index_select(0, w.idx_f) - w.cur;
        const torch::Tensor yb = w.past.index_select(0, w.idx_b) - w.cur;
        w0 = torch::exp(-((yf + yb).pow(2).sum(1) + 1e-6) * inv_2theta2) + 1e-6;
      }
      lengths.push_back(w.motion.detach().to(torch::kFloat32).norm(2, 1).mean());
      const double half = cvpr ? 0.5 : 1.0;
      auto [fs, ft] = chamfer_term(w.warped_f, w.fut, w.idx_f, w.idx_tf, w0, penalty);
      const torch::Tensor term_f = half * (fs + ft);
      chamfer_f.push_back(term_value(term_f));
      torch::Tensor sum = term_f;
      int n_terms = 1;
      if (o.past_term) {
        auto [ps, pt] = chamfer_term(w.warped_b, w.past, w.idx_b, w.idx_tb, w0, penalty);
        const torch::Tensor term_p = half * (ps + pt);
        chamfer_p.push_back(term_value(term_p));
        sum = sum + term_p;
        ++n_terms;
      }
      fg = cvpr ? sum / double(n_terms) : sum;
      if (w.knn_idx.defined()) {
        auto [nbr, mask] = dense ? smooth_neighbours_dense(w.knn_idx, w.knn_d2, o) : smooth_neighbours(w.knn_idx, w.knn_d2, o);
        torch::Tensor sm = smoothness(w.motion, nbr, mask);
        if (sm.defined()) {
          smooth.push_back(term_value(sm));
          fg = fg + o.smooth_weight * sm;
        }
      }
    }

    if (cvpr) {
      if (!w.valid) continue;  // the public code drops the whole sample (its BG term too)
      if (!s.non_empty.defined())
        throw InputError("motion loss: the cvpr_ccd combination needs the non_empty_map of every sample");
      const torch::Tensor ne = s.non_empty.detach().reshape({-1}).to(dev, torch::kFloat32) > 0;
      if (ne.size(0) != grid.size_x() * grid.size_y())
        throw InputError("motion loss: non_empty_map does not match the grid");
      std::vector<std::uint8_t> has_fg = cell_mask(w.cur_host, grid);
      const torch::Tensor fg_cells =
          torch::from_blob(has_fg.data(), {std::int64_t(has_fg.size())}, torch::kUInt8).to(dev, torch::kBool);
      const torch::Tensor m_fg = ne & fg_cells;
      const torch::Tensor m_bg = ne & ~fg_cells;
      const double n_fg = m_fg.sum().item<double>(), n_bg = m_bg.sum().item<double>();
      const torch::Tensor abs_d = d.reshape({2, -1}).abs().sum(0);  // |Dx| + |Dy| per cell
      const torch::Tensor bg = (abs_d * m_bg.to(abs_d.dtype())).sum() / (n_bg + 1e-6);
      statics.push_back(term_value(bg));
      sample_losses.push_back((fg * n_fg + o.static_weight * bg * n_bg) / (n_fg + n_bg + 1e-6));
    } else {
      if (w.valid) sample_losses.push_back(fg);
      if (o.static_weight > 0 && s.static_points.defined() && s.static_points.numel() > 0) {
        const torch::Tensor st = as_points(s.static_points, "static points");
        const torch::Tensor all = s.current_all.defined() ? as_points(s.current_all, "current_all points")
                                                          : as_points(s.current, "current points");
        const std::vector<std::uint8_t> has_fg = cell_mask(all, grid);
        const torch::Tensor cells = cell_index(st, grid);
        std::vector<std::int64_t> keep;
        auto ca = cells.accessor<std::int64_t, 1>();
        for (std::int64_t i = 0; i < st.size(0); ++i)
          if (!has_fg[std::size_t(ca[i])]) keep.push_back(i);
        if (!keep.empty()) {
          const torch::Tensor kept = st.index_select(0, torch::tensor(keep, i64));
          statics.push_back(point_motion(d, kept, grid).abs().sum(1).mean());
        }
      }
    }
  }

  auto mean_of = [](const std::vector<torch::Tensor>& v) { return torch::stack(v).mean(); };
  torch::Tensor total = (disp * 0).sum();  // keeps the graph, so that backward() works when all is skipped
  if (cvpr) {
    if (!sample_losses.empty()) total = mean_of(sample_losses);
  } else {
    if (!sample_losses.empty()) total = total + mean_of(sample_losses);
    if (!statics.empty()) total = total + o.static_weight * mean_of(statics);
  }
  for (const auto& [name, values] : {std::pair<const char*, const std::vector<torch::Tensor>*>{"chamfer_future", &chamfer_f},
                                     {"chamfer_past", &chamfer_p}, {"smooth", &smooth}, {"static", &statics}}) {
    if (values->empty()) continue;
    const torch::Tensor t = mean_of(*values);
    res.terms[name] = t.item<double>();
    if (term_graphs) res.term_tensors[name] = t;
  }
  if (!lengths.empty()) res.terms["motion_length"] = mean_of(lengths).item<double>();  // a diagnostic, not in total
  res.terms["total"] = total.item<double>();
  res.total = total;
  return res;
}

}  // namespace motionlab::loss
