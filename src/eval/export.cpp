#include "eval/export.hpp"

#include <unistd.h>

#include "core/error.hpp"
#include "core/fs.hpp"

namespace fs = std::filesystem;

namespace motionlab::eval {

namespace {

constexpr const char* kGtDisp = "eval_gt_disp";
constexpr const char* kValid = "eval_valid";
constexpr const char* kPred = "eval_pred_disp_0p5s";
constexpr const char* kFgbg = "eval_fgbg_logits";
constexpr const char* kCategory = "eval_cat_map";
constexpr const char* kNonEmpty = "eval_non_empty";
constexpr const char* kSamples = "eval_samples.json";

fs::path npy_path(const fs::path& dir, const char* name) { return dir / (std::string(name) + ".npy"); }

NpyArray load_f32(const fs::path& dir, const char* name, bool required) {
  const auto p = npy_path(dir, name);
  if (!fs::exists(p)) {
    if (required) throw InputError(p.string() + ": missing input");
    return {};
  }
  NpyArray a = read_npy(p);
  if (a.dtype != DType::kFloat32) throw InputError(p.string() + ": " + dtype_name(a.dtype) + ", expected float32");
  require_finite(a, p.string());  // a diverged model's NaN would give NaN metrics without a word
  return a;
}

}  // namespace

void ExportArrays::add(const EvalSample& s, const std::string& name) {
  if (steps >= 0 && (steps != s.steps || H != s.H || W != s.W)) {
    throw InputError(name + ": " + std::to_string(s.steps) + " future sweeps on a " + std::to_string(s.H) + " x " +
                     std::to_string(s.W) + " grid, the samples before it " + std::to_string(steps) + " on " +
                     std::to_string(H) + " x " + std::to_string(W));
  }
  steps = s.steps, H = s.H, W = s.W;
  const std::size_t hw = std::size_t(H * W), S = std::size_t(steps);
  auto put = [](std::vector<float>& v, const float* p, std::size_t n) {
    if (p) v.insert(v.end(), p, p + n);
    else v.insert(v.end(), n, 0.0f);
  };
  put(gt_disp, s.gt_disp, S * hw * 2);
  put(valid, s.valid, S * hw);
  put(pred, s.pred, 2 * hw);
  has_fgbg = has_fgbg && s.fgbg;
  if (s.fgbg) put(fgbg, s.fgbg, 2 * hw);
  put(category, s.category, hw * 5);
  put(non_empty, s.non_empty, hw);
  names.push_back(name);
}

void write_export(const fs::path& dir, const ExportArrays& a, const nlohmann::json& metrics, const std::string& run_id,
                  const std::string& split, const EvalOptions& options) {
  const std::int64_t N = a.size(), S = std::max<std::int64_t>(a.steps, 0), H = a.H, W = a.W;
  const fs::path tmp = dir.parent_path() / (dir.filename().string() + ".partial-" + std::to_string(::getpid()));
  fs::remove_all(tmp);
  fs::create_directories(tmp);
  try {
    auto npy = [&](const char* name, const std::vector<float>& v, std::vector<std::int64_t> shape) {
      write_npy(npy_path(tmp, name), NpyArray::from(DType::kFloat32, std::move(shape), v));
    };
    npy(kGtDisp, a.gt_disp, {N, S, H, W, 2});
    npy(kValid, a.valid, {N, S, H, W});
    npy(kPred, a.pred, {N, 2, H, W});
    if (a.has_fgbg) npy(kFgbg, a.fgbg, {N, 2, H, W});
    npy(kCategory, a.category, {N, H, W, 5});
    npy(kNonEmpty, a.non_empty, {N, H, W});
    const nlohmann::json protocol{{"static_threshold", options.static_threshold}, {"fast_to", options.fast_to}};
    write_file_atomic(tmp / kSamples, nlohmann::json{{"run_id", run_id}, {"split", split}, {"samples", a.names},
                                                     {"protocol", protocol}}.dump(2) + "\n");
    write_file_atomic(tmp / "metrics.json", metrics.dump(2) + "\n");
    if (fs::exists(dir)) fs::remove(dir);  // empty (the caller checked before evaluating)
    fs::rename(tmp, dir);
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);
    throw;
  }
}

EvalOptions export_protocol(const fs::path& dir) {
  EvalOptions o;
  const auto p = dir / kSamples;
  if (!fs::exists(p)) return o;
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(p));
  } catch (const std::exception& e) {
    throw InputError(p.string() + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object() || !j.contains("protocol")) return o;  // an export of an earlier version: the nuScenes bounds
  const auto& q = j["protocol"];
  const auto number = [&](const char* key, double& out, double lo, double hi) {
    if (!q.is_object() || !q.contains(key)) return;
    if (!q[key].is_number() || !(q[key].get<double>() > lo && q[key].get<double>() <= hi))
      throw InputError(p.string() + ": protocol." + key + ": expected a number in (" + std::to_string(lo) + ", " +
                       std::to_string(hi) + "]");
    out = q[key].get<double>();
  };
  number("static_threshold", o.static_threshold, 0, 1);
  number("fast_to", o.fast_to, 5, 1000);
  return o;
}

std::vector<std::string> export_sample_names(const fs::path& dir) {
  const auto p = dir / kSamples;
  if (!fs::exists(p)) return {};
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(read_file(p));
  } catch (const std::exception& e) {
    throw InputError(p.string() + ": not valid JSON (" + e.what() + ")");
  }
  if (!j.contains("samples") || !j["samples"].is_array()) throw InputError(p.string() + ": field 'samples' missing or not a list");
  std::vector<std::string> names;
  for (const auto& v : j["samples"]) {
    if (!v.is_string()) throw InputError(p.string() + ": field 'samples' holds a non-string");
    names.push_back(v.get<std::string>());
  }
  return names;
}

ExportInputs read_export(const fs::path& dir, const fs::path& fgbg_dir) {
  const bool other_head = !fgbg_dir.empty() && fgbg_dir != dir;
  const fs::path head_dir = other_head ? fgbg_dir : dir;
  if (other_head) {
    const auto a = export_sample_names(dir), b = export_sample_names(head_dir);
    if (!a.empty() && !b.empty() && a != b) {
      throw InputError((head_dir / kSamples).string() + ": field 'samples' differs from " + (dir / kSamples).string() +
                       " (the FG/BG logits must be of the same samples, in order)");
    }
  }
  ExportInputs in;
  in.options = export_protocol(dir);
  in.gt = load_f32(dir, kGtDisp, true), in.valid = load_f32(dir, kValid, true), in.pred = load_f32(dir, kPred, true);
  in.fgbg = load_f32(head_dir, kFgbg, other_head);
  in.category = load_f32(dir, kCategory, false), in.non_empty = load_f32(dir, kNonEmpty, false);
  // One sample (steps, H, W, 2) or a batch (N, steps, H, W, 2).
  const bool batched = in.gt.shape.size() == 5;
  if (in.gt.shape.size() != 4 && !batched) {
    throw InputError(npy_path(dir, kGtDisp).string() + ": expected (steps, H, W, 2) or (N, steps, H, W, 2), got " +
                     shape_string(in.gt.shape));
  }
  const std::size_t o = batched ? 1 : 0;
  in.N = batched ? in.gt.shape[0] : 1, in.S = in.gt.shape[o], in.H = in.gt.shape[o + 1], in.W = in.gt.shape[o + 2];
  auto expect = [&](const NpyArray& a, const fs::path& from, const char* name, std::vector<std::int64_t> shape, const char* hint) {
    if (a.data.empty()) return;
    if (batched) shape.insert(shape.begin(), in.N);
    if (a.shape != shape) {
      throw InputError(npy_path(from, name).string() + ": shape " + shape_string(a.shape) + ", expected " +
                       shape_string(shape) + hint);
    }
  };
  expect(in.valid, dir, kValid, {in.S, in.H, in.W}, "");
  expect(in.pred, dir, kPred, {2, in.H, in.W}, "");
  expect(in.fgbg, head_dir, kFgbg, {2, in.H, in.W}, other_head ? " (those of --inputs)" : "");
  expect(in.category, dir, kCategory, {in.H, in.W, 5}, "");
  expect(in.non_empty, dir, kNonEmpty, {in.H, in.W}, "");
  if (!in.fgbg.data.empty() && (in.category.data.empty() || in.non_empty.data.empty())) {
    throw InputError(dir.string() + ": FG/BG logits given without " + kCategory + ".npy and " + kNonEmpty + ".npy");
  }
  return in;
}

EvalSample ExportInputs::sample(std::int64_t n) const {
  const std::size_t hw = std::size_t(H * W), k = std::size_t(n);
  EvalSample s;
  s.steps = int(S), s.H = int(H), s.W = int(W);
  s.gt_disp = gt.as<float>() + k * std::size_t(S) * hw * 2;
  s.valid = valid.as<float>() + k * std::size_t(S) * hw;
  s.pred = pred.as<float>() + k * 2 * hw;
  // The category map also serves a model without a FG/BG head (the GT-zeroing diagnostic, static split).
  if (!fgbg.data.empty()) s.fgbg = fgbg.as<float>() + k * 2 * hw;
  if (!category.data.empty()) s.category = category.as<float>() + k * hw * 5;
  if (!non_empty.data.empty()) s.non_empty = non_empty.as<float>() + k * hw;
  return s;
}

}  // namespace motionlab::eval
