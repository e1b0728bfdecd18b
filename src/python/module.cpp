// The Python module `motionlab`: motionlab's losses on CPU tensors from PyTorch, with LibTorch's autograd
// (the tensors it returns carry their graph: `loss.backward()` in Python runs the C++ backward). Options are
// the keys of `motionlab loss eval` (loss/loss_call.hpp) as keyword arguments, nested ones as dicts
// (penalty={"name": "cauchy", "scale": 0.5}): the same names and checks as the config, and a bad one is a
// ValueError that names it. docs/python.md is the guide.
#include <torch/extension.h>

#include <map>
#include <string>
#include <vector>

#include "loss/loss_call.hpp"
#include "core/error.hpp"
#include "core/strings.hpp"
#include "loss/motion_loss.hpp"
#include "loss/penalty.hpp"
#include "loss/seg_loss.hpp"

namespace py = pybind11;
using namespace motionlab;

namespace {

// A keyword argument's value as the YAML text an override takes ("key=value"); dicts recurse with dots.
void to_overrides(const std::string& key, const py::handle& v, std::vector<std::string>& out) {
  if (py::isinstance<py::dict>(v)) {
    for (const auto& [k, sub] : v.cast<py::dict>()) to_overrides(key + "." + py::str(k).cast<std::string>(), sub, out);
    return;
  }
  auto scalar = [&](const py::handle& x) -> std::string {
    if (x.is_none()) throw InputError(key + ": None is not a value (leave the argument out for its default)");
    if (py::isinstance<py::bool_>(x)) return x.cast<bool>() ? "true" : "false";
    if (py::isinstance<py::int_>(x) || py::isinstance<py::float_>(x)) return py::repr(x).cast<std::string>();
    if (py::isinstance<py::str>(x)) {
      const std::string s = x.cast<std::string>();
      // Quoted, so that YAML keeps a string a string ("1e3" stays text and a name cannot smuggle a list in).
      std::string q = "'";
      for (char c : s) q += c == '\'' ? std::string("''") : std::string(1, c);
      return q + "'";
    }
    throw InputError(key + ": expected a number, bool, string, list or dict, got " +
                     py::str(py::type::handle_of(x).attr("__name__")).cast<std::string>());
  };
  if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    std::vector<std::string> items;
    for (const auto& x : v) items.push_back(scalar(x));
    out.push_back(key + "=[" + join(items, ", ") + "]");
    return;
  }
  out.push_back(key + "=" + scalar(v));
}

loss::LossCallConfig call_config(const std::string& preset, const py::kwargs& kw, const char* fn) {
  if (preset != "fgbg_seg") {
    try {
      loss::loss_presets().get(preset);
    } catch (const InputError& e) {
      throw InputError(std::string("motionlab.") + fn + ": preset: " + e.what());
    }
  }
  std::vector<std::string> overrides;
  for (const auto& [k, v] : kw) to_overrides(py::str(k).cast<std::string>(), v, overrides);
  return loss::loss_call_config(preset, overrides, std::string("motionlab.") + fn);
}

// One tensor per sample: a tensor (a batch of one) or a list of B tensors (None: none). `points`: each is
// checked to be (N, 3).
std::vector<torch::Tensor> per_sample(const py::object& o, std::size_t batch, const char* name, bool optional,
                                      bool points = true) {
  std::vector<torch::Tensor> out;
  if (o.is_none()) {
    if (!optional) throw InputError(std::string(name) + ": required");
    out.resize(batch);
    return out;
  }
  if (THPVariable_Check(o.ptr())) {
    out.push_back(o.cast<torch::Tensor>());
  } else if (py::isinstance<py::list>(o) || py::isinstance<py::tuple>(o)) {
    for (const auto& x : o) {
      if (x.is_none()) out.emplace_back();
      else if (THPVariable_Check(x.ptr())) out.push_back(x.cast<torch::Tensor>());
      else throw InputError(std::string(name) + ": a list of tensors, one per sample, holds a " +
                            py::str(py::type::handle_of(x).attr("__name__")).cast<std::string>());
    }
  } else {
    throw InputError(std::string(name) + ": expected a tensor or a list of tensors (one per sample)");
  }
  if (out.size() != batch)
    throw InputError(std::string(name) + ": " + std::to_string(out.size()) + " point set(s) for a batch of " + std::to_string(batch));
  for (const auto& t : out) {
    if (!t.defined()) continue;
    if (!t.device().is_cpu()) throw InputError(std::string(name) + ": CPU tensors only (the module is the CPU build)");
    if (!points) continue;
    if (t.dim() != 2 || t.size(1) != 3) throw InputError(std::string(name) + ": expected (N, 3) points, got " + c10::str(t.sizes()));
  }
  return out;
}

loss::NeighbourSearch search_of(const std::string& s) {
  if (s == "auto") return loss::NeighbourSearch::kAuto;
  if (s == "kd_tree") return loss::NeighbourSearch::kKdTree;
  if (s == "dense") return loss::NeighbourSearch::kDense;
  throw InputError("search: expected auto, kd_tree or dense, got '" + s + "'");
}

torch::Tensor bev_input(const torch::Tensor& t, const char* name) {
  if (!t.device().is_cpu()) throw InputError(std::string(name) + ": CPU tensors only (the module is the CPU build)");
  if (!t.is_floating_point()) throw InputError(std::string(name) + ": expected a floating-point tensor, got " + std::string(c10::toString(t.scalar_type())));
  if (t.dim() == 3) return t.unsqueeze(0);
  return t;
}

// Every motionlab error becomes a Python ValueError (bad input) or RuntimeError, with its one-line message.
template <class F>
auto guarded(F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const InputError& e) {
    throw py::value_error(one_line(e.what()));
  } catch (const Error& e) {
    throw std::runtime_error(one_line(e.what()));
  }
}

py::tuple motion_loss(const torch::Tensor& disp_in, const py::object& past, const py::object& current, const py::object& future,
                      const py::object& static_points, const py::object& current_all, const py::object& non_empty,
                      const std::string& preset, const std::string& search, int threads, bool term_tensors,
                      const py::kwargs& kw) {
  return guarded([&] {
    const loss::LossCallConfig cfg = call_config(preset, kw, "motion_loss");
    const torch::Tensor disp = bev_input(disp_in, "disp");
    if (disp.dim() != 4) throw InputError("disp: expected (B, 2, H, W) or (2, H, W), got " + c10::str(disp_in.sizes()));
    const std::size_t b = std::size_t(disp.size(0));
    const auto P = per_sample(past, b, "past", true), C = per_sample(current, b, "current", false),
               F = per_sample(future, b, "future", false), S = per_sample(static_points, b, "static_points", true),
               A = per_sample(current_all, b, "current_all", true), N = per_sample(non_empty, b, "non_empty", true, false);
    std::vector<loss::MotionLossSample> batch(b);
    for (std::size_t i = 0; i < b; ++i) batch[i] = {P[i], C[i], F[i], A[i], S[i], N[i]};
    loss::LossResult r;
    {
      py::gil_scoped_release release;
      r = loss::motion_loss(disp, batch, cfg.loss, cfg.grid(), cfg.epoch, threads > 0 ? threads : at::get_num_threads(),
                            search_of(search), term_tensors);
    }
    py::dict terms;
    for (const auto& [k, v] : r.terms) terms[py::str(k)] = v;
    for (const auto& [k, t] : r.term_tensors) terms[py::str(k)] = t;  // term_tensors: each term with its graph
    terms["skipped_samples"] = r.skipped_samples;
    return py::make_tuple(r.total, terms);
  });
}

torch::Tensor penalty(const torch::Tensor& residual, const py::kwargs& kw) {
  return guarded([&] {
    std::vector<std::string> overrides;
    for (const auto& [k, v] : kw) to_overrides("penalty." + py::str(k).cast<std::string>(), v, overrides);
    const loss::LossCallConfig cfg = loss::loss_call_config("", overrides, "motionlab.penalty");
    if (!residual.device().is_cpu()) throw InputError("residual: CPU tensors only (the module is the CPU build)");
    if (residual.dim() != 2 || residual.size(1) != 3)
      throw InputError("residual: expected (N, 3), got " + c10::str(residual.sizes()));
    return loss::apply_penalty(residual, cfg.loss.penalty);
  });
}

torch::Tensor fgbg_seg_loss(const torch::Tensor& logits_in, const py::object& points, const py::object& labels,
                            const py::object& weights, const py::kwargs& kw) {
  return guarded([&] {
    const loss::LossCallConfig cfg = call_config("fgbg_seg", kw, "fgbg_seg_loss");
    const torch::Tensor logits = bev_input(logits_in, "logits");
    if (logits.dim() != 4 || logits.size(1) != 2)
      throw InputError("logits: expected (B, 2, H, W) or (2, H, W), got " + c10::str(logits_in.sizes()));
    const std::size_t b = std::size_t(logits.size(0));
    const auto P = per_sample(points, b, "points", false);
    std::vector<torch::Tensor> L;
    if (THPVariable_Check(labels.ptr())) L.push_back(labels.cast<torch::Tensor>());
    else for (const auto& x : labels) L.push_back(x.cast<torch::Tensor>());
    if (L.size() != b) throw InputError("labels: " + std::to_string(L.size()) + " label set(s) for a batch of " + std::to_string(b));
    std::vector<double> w(b, 1.0);
    if (!weights.is_none()) {
      w = weights.cast<std::vector<double>>();
      if (w.size() != b) throw InputError("weights: " + std::to_string(w.size()) + " weight(s) for a batch of " + std::to_string(b));
    }
    std::vector<loss::SegLossSample> batch(b);
    for (std::size_t i = 0; i < b; ++i) {
      if (L[i].dim() != 1 || L[i].size(0) != P[i].size(0))
        throw InputError("labels[" + std::to_string(i) + "]: expected (" + std::to_string(P[i].size(0)) + ",) codes 1 = BG, 2 = FG, 3 = none, got " +
                         c10::str(L[i].sizes()));
      batch[i] = {P[i].to(torch::kFloat32), L[i].to(torch::kUInt8), w[i]};
    }
    return loss::fgbg_seg_loss(logits, batch, cfg.alpha_bg, cfg.grid());
  });
}

py::dict preset_options(const std::string& name) {
  return guarded([&] {
    const auto j = loss::shape_json(loss::loss_presets().get(name).options);
    return py::module_::import("json").attr("loads")(j.dump()).cast<py::dict>();
  });
}

}  // namespace

PYBIND11_MODULE(motionlab, m) {
  py::module_::import("torch");  // its tensor type and libtorch_python first, whatever the user imported
  m.doc() = "motionlab's motion losses (Chamfer family, RCCD, smoothness, FG/BG segmentation) on CPU tensors, "
            "with LibTorch's autograd. Options are the keys of `motionlab loss eval` (docs/python.md).";
  m.def("motion_loss", &motion_loss, py::arg("disp"), py::arg("past"), py::arg("current"), py::arg("future"), py::kw_only(),
        py::arg("static_points") = py::none(), py::arg("current_all") = py::none(), py::arg("non_empty") = py::none(),
        py::arg("preset") = "rccd_smooth", py::arg("search") = "auto", py::arg("threads") = 0,
        py::arg("term_tensors") = false,
        "motion_loss(disp, past, current, future, *, static_points=None, current_all=None, non_empty=None, "
        "preset='rccd_smooth', search='auto', threads=0, term_tensors=False, **options) -> (total, terms)\n\n"
        "disp: (B, 2, H, W) or (2, H, W) predicted 0.5 s BEV motion (float32 or float64); past / current / future: "
        "(N, 3) points of each sample in the current frame (a tensor for B = 1, else a list of B). options: "
        "epoch, x_range, y_range, voxel_size, static_weight, conf_warmup_epochs, penalty_warmup_epochs, "
        "penalty={name, scale, alpha, truncation}, past_term, reweight, theta2, smooth_weight, smooth_k, "
        "smooth_radius, combination ('paper' | 'cvpr_ccd'). terms: each term's batch value, motion_length, "
        "skipped_samples; with term_tensors=True the terms chamfer_future, chamfer_past, smooth and static are "
        "tensors with their autograd graphs (to differentiate one term alone).");
  m.def("penalty", &penalty, py::arg("residual"),
        "penalty(residual, **options) -> (N,) rho of (N, 3) residuals; options: name, scale, alpha, truncation");
  m.def("fgbg_seg_loss", &fgbg_seg_loss, py::arg("logits"), py::arg("points"), py::arg("labels"), py::kw_only(),
        py::arg("weights") = py::none(),
        "fgbg_seg_loss(logits, points, labels, *, weights=None, **options) -> scalar; logits (B, 2, H, W) with "
        "channel 0 = BG, labels uint8 per point (1 = BG, 2 = FG, 3 = unannotated); options: alpha_bg, x_range, "
        "y_range, voxel_size");
  m.def("presets", [] { return loss::loss_presets().names(); }, "The loss presets (motionlab list loss)");
  m.def("penalties", [] { return loss::penalty_names(); }, "The penalty names (motionlab list penalty)");
  m.def("preset_options", &preset_options, py::arg("name"), "A preset's options as a dict");
  m.attr("__version__") = MOTIONLAB_PY_VERSION;
}
