#include "model/checkpoint.hpp"

#include <cstring>
#include <map>
#include <set>
#include <sstream>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/npy_torch.hpp"
#include "core/torch_zip.hpp"

namespace fs = std::filesystem;

namespace motionlab::model {

namespace {
constexpr const char* kFormat = "motionlab-checkpoint";
constexpr int kVersion = 1;

std::string list_some(const std::vector<std::string>& v, std::size_t n = 4) {
  std::string s;
  for (std::size_t i = 0; i < v.size() && i < n; ++i) s += (i ? ", " : "") + v[i];
  if (v.size() > n) s += ", ... (" + std::to_string(v.size()) + " in all)";
  return s;
}
}  // namespace

nlohmann::json options_to_json(const ModelOptions& o) {
  return {{"frames", o.frames}, {"height_channels", o.height_channels}, {"width", o.width},
          {"grid_h", o.grid_h}, {"grid_w", o.grid_w}, {"future_steps", o.future_steps}};
}

ModelOptions options_from_json(const nlohmann::json& j, const std::string& where) {
  try {
    ModelOptions o;
    o.frames = j.at("frames").get<int>();
    o.height_channels = j.at("height_channels").get<int>();
    o.width = j.at("width").get<double>();
    o.grid_h = j.value("grid_h", 256);
    o.grid_w = j.value("grid_w", 256);
    o.future_steps = j.value("future_steps", 20);
    return o;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(where + ": model options: " + e.what());
  }
}

std::vector<std::pair<std::string, torch::Tensor>> state_dict(const torch::nn::Module& m) {
  std::vector<std::pair<std::string, torch::Tensor>> out;
  for (const auto& p : m.named_parameters()) out.emplace_back(p.key(), p.value());
  for (const auto& b : m.named_buffers()) out.emplace_back(b.key(), b.value());
  return out;
}

void save_checkpoint(const fs::path& path, NetworkImpl& net, const nlohmann::json& extra,
                     torch::optim::Optimizer* optimizer) {
  torch::serialize::OutputArchive ar;
  nlohmann::json meta = extra.is_object() ? extra : nlohmann::json::object();
  meta["format"] = kFormat;
  meta["version"] = kVersion;
  meta["model"] = net.name();
  meta["options"] = options_to_json(net.options());
  std::vector<std::string> keys;
  for (const auto& p : net.named_parameters()) {
    ar.write("p/" + p.key(), p.value().detach().to(torch::kCPU));  // host tensors: a checkpoint loads anywhere
    keys.push_back(p.key());
  }
  for (const auto& b : net.named_buffers()) {
    ar.write("b/" + b.key(), b.value().detach().to(torch::kCPU), /*is_buffer=*/true);
    keys.push_back(b.key());
  }
  meta["keys"] = keys;
  meta["has_optimizer"] = optimizer != nullptr;
  ar.write("meta", c10::IValue(meta.dump()));
  if (optimizer) {
    torch::serialize::OutputArchive opt;
    optimizer->save(opt);
    ar.write("optimizer", opt);
  }
  std::ostringstream bytes;
  ar.save_to(bytes);
  write_file_atomic(path, bytes.str());
}

namespace {

torch::serialize::InputArchive open_archive(const fs::path& path, nlohmann::json& meta) {
  if (!fs::exists(path)) throw InputError(path.string() + ": no such checkpoint");
  torch::serialize::InputArchive ar;
  try {
    ar.load_from(path.string(), torch::Device(torch::kCPU));  // a GPU run's optimizer state too
  } catch (const c10::Error& e) {
    throw InputError(path.string() + ": not a motionlab checkpoint (cannot open the archive: " +
                     std::string(e.what_without_backtrace()).substr(0, 120) + ")");
  }
  c10::IValue m;
  if (!ar.try_read("meta", m) || !m.isString())
    throw InputError(path.string() + ": not a motionlab checkpoint (no meta record; import reference .pth files "
                                     "with `motionlab model import`)");
  try {
    meta = nlohmann::json::parse(m.toStringRef());
  } catch (const nlohmann::json::exception&) {
    throw InputError(path.string() + ": corrupt checkpoint meta record");
  }
  if (meta.value("format", "") != kFormat) throw InputError(path.string() + ": not a motionlab checkpoint");
  if (meta.value("version", 0) > kVersion)
    throw InputError(path.string() + ": checkpoint version " + std::to_string(meta.value("version", 0)) +
                     " is newer than this motionlab (" + std::to_string(kVersion) + ")");
  return ar;
}

}  // namespace

LoadedNetwork load_checkpoint(const fs::path& path, const std::string& expected_model) {
  nlohmann::json meta;
  torch::serialize::InputArchive ar = open_archive(path, meta);
  const std::string name = meta.value("model", "");
  if (!expected_model.empty() && name != expected_model)
    throw InputError(path.string() + ": holds a " + name + ", not a " + expected_model);
  LoadedNetwork out{make_network(name, options_from_json(meta.value("options", nlohmann::json::object()), path.string())),
                    meta};
  torch::NoGradGuard ng;
  std::set<std::string> stored;
  for (const auto& k : meta.value("keys", std::vector<std::string>{})) stored.insert(k);
  std::vector<std::string> missing;
  auto load_one = [&](const std::string& prefix, const std::string& key, torch::Tensor& dst, bool buffer) {
    torch::Tensor t;
    if (!ar.try_read(prefix + key, t, buffer)) {
      missing.push_back(key);
      return;
    }
    if (t.sizes() != dst.sizes())
      throw InputError(path.string() + ": " + key + " has shape " + c10::str(t.sizes()) + ", the model expects " +
                       c10::str(dst.sizes()));
    dst.copy_(t);
    stored.erase(key);
  };
  for (auto& p : out.net->named_parameters()) load_one("p/", p.key(), p.value(), false);
  for (auto& b : out.net->named_buffers()) load_one("b/", b.key(), b.value(), true);
  if (!missing.empty()) throw InputError(path.string() + ": missing keys " + list_some(missing));
  if (!stored.empty())
    throw InputError(path.string() + ": unexpected keys " + list_some({stored.begin(), stored.end()}));
  return out;
}

bool load_optimizer_state(const fs::path& path, torch::optim::Optimizer& optimizer) {
  nlohmann::json meta;
  torch::serialize::InputArchive ar = open_archive(path, meta);
  torch::serialize::InputArchive opt;
  if (!ar.try_read("optimizer", opt)) return false;
  optimizer.load(opt);
  return true;
}

void import_reference_state(const fs::path& ref, NetworkImpl& net) {
  const TorchCheckpoint ck = read_torch_checkpoint(ref);
  std::map<std::string, const StoredTensor*> by_key;
  for (const auto& [k, t] : ck.state_dict) {
    const std::string key = k.rfind("module.", 0) == 0 ? k.substr(7) : k;
    if (!by_key.emplace(key, &t).second) throw InputError(ref.string() + ": duplicate key " + key);
  }
  std::vector<std::string> missing, extra;
  std::vector<std::pair<torch::Tensor, const StoredTensor*>> plan;
  for (auto& [key, dst] : state_dict(net)) {
    auto it = by_key.find(key);
    if (it == by_key.end()) {
      missing.push_back(key);
      continue;
    }
    const StoredTensor& src = *it->second;
    if (std::vector<std::int64_t>(dst.sizes().begin(), dst.sizes().end()) != src.shape)
      throw InputError(ref.string() + ": " + key + " has shape " + shape_string(src.shape) + ", " + net.name() +
                       " expects " + c10::str(dst.sizes()));
    const bool int_buffer = dst.scalar_type() == torch::kInt64;
    if ((int_buffer && src.dtype != DType::kInt64) || (!int_buffer && src.dtype != DType::kFloat32))
      throw InputError(ref.string() + ": " + key + " is " + dtype_name(src.dtype) + ", expected " +
                       (int_buffer ? "int64" : "float32"));
    plan.emplace_back(dst, &src);
    by_key.erase(it);
  }
  for (const auto& [k, t] : by_key) extra.push_back(k);
  if (!missing.empty())
    throw InputError(ref.string() + ": missing keys for " + net.name() + ": " + list_some(missing));
  if (!extra.empty()) throw InputError(ref.string() + ": unexpected keys for " + net.name() + ": " + list_some(extra));
  torch::NoGradGuard ng;
  for (auto& [dst, src] : plan) dst.copy_(to_tensor(src->contiguous()));
}

}  // namespace motionlab::model
