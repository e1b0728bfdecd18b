#include "data/prepare.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <atomic>
#include <unordered_map>

#include "core/error.hpp"
#include "core/signals.hpp"
#include "core/strings.hpp"
#include "core/fs.hpp"
#include "core/progress.hpp"
#include "core/sha256.hpp"
#include "core/threads.hpp"
#include "data/bev.hpp"
#include "data/gt.hpp"
#include "data/labels.hpp"
#include "data/pointcloud.hpp"
#include "data/sample_record.hpp"
#include "data/waymo/prepare_waymo.hpp"
#include "geometry/ground.hpp"
#include "geometry/transform.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::data {

BevGrid grid_of(const config::DataConfig& d) {
  BevGrid g;
  g.x_range = d.x_range, g.y_range = d.y_range, g.z_range = d.z_range;
  g.voxel = d.voxel_size;
  return g;
}

// The ground options in the cache key, from their one declaration (geometry/ground_options.hpp). The keys
// cache format 1 hashed are always present, under the names it used (the fit box as x/y/z_range); a key
// declared since then enters only off its default, so that adding an option keeps every existing cache.
json ground_cache_json(const geometry::GroundOptions& g) {
  static const std::vector<std::string> kFormat1 = {
      "method", "iterations", "candidate_max_z", "distance", "max_angle_deg", "close", "fit_x_range", "fit_y_range",
      "fit_z_range", "crop", "refit", "zone_distance", "zone_seed", "zone_max_tilt_deg", "zone_max_elevation",
      "zone_min_points"};
  const json all = config::to_json(g, false), changed = config::to_json(g, true);
  json out = json::object();
  for (const auto& [key, value] : all.items()) {
    const bool format1 = std::find(kFormat1.begin(), kFormat1.end(), key) != kFormat1.end();
    if (!format1 && !changed.contains(key)) continue;
    out[key.rfind("fit_", 0) == 0 ? key.substr(4) : key] = value;
  }
  return out;
}

std::string data_config_hash(const config::DataConfig& d, const fs::path& root, const std::string& version) {
  json j{{"cache_format", kCacheFormatVersion},
         {"x_range", d.x_range},
         {"y_range", d.y_range},
         {"z_range", d.z_range},
         {"voxel_size", d.voxel_size},
         {"num_frames", d.num_frames},
         {"frame_stride", d.frame_stride},
         {"future_sweeps", d.future_sweeps},
         {"legacy_close_removal", d.legacy_close_removal},
         {"annotation_seed", d.annotation_seed},
         {"ground", ground_cache_json(d.ground)},
         {"version", version}};
  if (d.format == "waymo") {  // a key added later: in the hash only off its default, so old caches keep theirs
    j["format"] = d.format;
    j["dataset"] = waymo::waymo_fingerprint(root);
    return sha256_hex(j.dump());
  }
  // Dataset fingerprint: the scene table's bytes and the sizes of the big tables (moving the folder keeps it).
  const fs::path tables = root / version;
  std::error_code ec;
  j["dataset"] = {{"scene", fs::exists(tables / "scene.json") ? sha256_hex(read_file(tables / "scene.json")) : ""},
                  {"sample_data_bytes", fs::file_size(tables / "sample_data.json", ec)},
                  {"sample_annotation_bytes", fs::file_size(tables / "sample_annotation.json", ec)}};
  if (fs::exists(root / "synth.json")) j["dataset"]["synth"] = sha256_hex(read_file(root / "synth.json"));
  return sha256_hex(j.dump());
}

fs::path default_cache_dir(const fs::path& cache_dir, const config::DataConfig& d) {
  const fs::path root(d.dataset);
  std::string name = root.filename().string();
  if (name.empty()) name = root.parent_path().filename().string();
  const std::string h = data_config_hash(d, root, d.version);
  return cache_dir / (name + "-" + h.substr(0, 12));
}

namespace {

geometry::Rigid rigid_of(const nuscenes::Pose& p) { return geometry::Rigid::from(p.translation, p.rotation); }

GtBox box_of(const nuscenes::Annotation& a) {
  GtBox b;
  b.center = Eigen::Vector3d(a.translation[0], a.translation[1], a.translation[2]);
  b.rotation = Eigen::Quaterniond(a.rotation[0], a.rotation[1], a.rotation[2], a.rotation[3]).normalized();
  b.size = Eigen::Vector3d(a.size[0], a.size[1], a.size[2]);
  return b;
}

GtBox to_reference(const GtBox& g, const geometry::Rigid& cs, const geometry::Rigid& ego) {
  const auto q = g.rotation;
  const geometry::Box r = geometry::box_to_reference({{g.center.x(), g.center.y(), g.center.z()}, {q.w(), q.x(), q.y(), q.z()}},
                                                     cs, ego);
  GtBox out;
  out.center = Eigen::Vector3d(r.center[0], r.center[1], r.center[2]);
  out.rotation = Eigen::Quaterniond(r.rotation[0], r.rotation[1], r.rotation[2], r.rotation[3]).normalized();
  out.size = g.size;
  return out;
}


}  // namespace

std::uint64_t ground_seed(const std::string& token) {
  const auto d = [&] {
    Sha256 h;
    h.update("ground/" + token);
    return h.digest();
  }();
  std::uint64_t s = 0;
  for (int i = 0; i < 8; ++i) s = (s << 8) | d[std::size_t(i)];
  return s;
}

void store_gt(SampleRecord& rec, GtResult&& gt, int steps) {
  rec.gt.steps = steps;
  for (const auto& c : gt.cells) rec.gt.cells.insert(rec.gt.cells.end(), {c[0], c[1]});
  rec.gt.disp = std::move(gt.disp);
  rec.gt.valid = std::move(gt.valid);
  rec.gt.category = std::move(gt.category);
}

void append_frame_voxels(SampleRecord& rec, const std::vector<float>& kept, const BevGrid& grid) {
  const auto occ = voxelize(kept.data(), kept.size() / 3, grid);
  const std::int64_t H = grid.size_x(), W = grid.size_y(), C = grid.size_z();
  std::int32_t count = 0;
  for (std::int64_t i = 0; i < H; ++i)
    for (std::int64_t j = 0; j < W; ++j)
      for (std::int64_t k = 0; k < C; ++k)
        if (occ[std::size_t((i * W + j) * C + k)]) {
          rec.voxels.insert(rec.voxels.end(), {std::uint16_t(i), std::uint16_t(j), std::uint16_t(k)});
          ++count;
        }
  rec.voxel_counts.push_back(count);
}

std::vector<float> synced_points(const nuscenes::Tables& t, int sweep, int reference, const BevGrid& grid,
                                 std::vector<std::uint32_t>* raw_index) {
  const auto& sd = t.lidar[std::size_t(sweep)];
  const auto& ref = t.lidar[std::size_t(reference)];
  const auto T = geometry::sweep_to_reference(rigid_of(t.calibrations[std::size_t(sd.calibrated_sensor)]),
                                              rigid_of(t.ego_poses[std::size_t(sd.ego_pose)]),
                                              rigid_of(t.calibrations[std::size_t(ref.calibrated_sensor)]),
                                              rigid_of(t.ego_poses[std::size_t(ref.ego_pose)]));
  PointCloud c = read_pcd_bin(t.root / sd.filename);
  geometry::transform_points(T, c.xyz.data(), c.size(), c.xyz.data());
  std::vector<float> kept;
  kept.reserve(c.xyz.size());
  for (std::size_t i = 0; i < c.size(); ++i) {
    const float x = c.xyz[3 * i], y = c.xyz[3 * i + 1], z = c.xyz[3 * i + 2];
    if (is_close_point(x, y) || !grid.contains(x, y, z)) continue;
    kept.insert(kept.end(), {x, y, z});
    if (raw_index) raw_index->push_back(std::uint32_t(i));
  }
  return kept;
}

GtInput gt_input_for(const nuscenes::Tables& t, const SampleSpec& spec, const std::vector<float>& current,
                     int future_sweeps) {
  const auto& ref = t.lidar[std::size_t(spec.back[0])];
  const auto cs_r = rigid_of(t.calibrations[std::size_t(ref.calibrated_sensor)]);
  const auto ego_r = rigid_of(t.ego_poses[std::size_t(ref.ego_pose)]);
  const auto& sample = t.samples[std::size_t(spec.sample)];
  GtInput gin;
  gin.points = current.data();
  gin.n = current.size() / 3;
  auto instance_box = [&](int sample_index, int instance) -> const nuscenes::Annotation* {
    for (int a : t.samples[std::size_t(sample_index)].annotations)
      if (t.annotations[std::size_t(a)].instance == instance) return &t.annotations[std::size_t(a)];
    return nullptr;
  };
  std::vector<int> instances;
  for (int a : sample.annotations) {
    const auto& ann = t.annotations[std::size_t(a)];
    gin.boxes.push_back(to_reference(box_of(ann), cs_r, ego_r));
    gin.categories.push_back(motion_category(t.category_name(ann)));
    instances.push_back(ann.instance);
  }
  const int steps = std::min<int>(future_sweeps, int(spec.forward.size()));
  for (int s = 0; s < steps; ++s) {
    const auto& sd = t.lidar[std::size_t(spec.forward[std::size_t(s)])];
    std::vector<std::optional<GtBox>> row(instances.size());
    const int curr = sd.sample;
    for (std::size_t a = 0; a < instances.size() && curr >= 0; ++a) {
      const auto* in_curr = instance_box(curr, instances[a]);
      if (!in_curr) continue;
      GtBox b = box_of(*in_curr);
      const auto& cs = t.samples[std::size_t(curr)];
      if (!sd.is_key_frame && !cs.prev.empty()) {
        auto pit = t.sample_index.find(cs.prev);
        if (pit != t.sample_index.end()) {
          if (const auto* in_prev = instance_box(pit->second, instances[a])) {
            b = interpolate_box(box_of(*in_prev), t.samples[std::size_t(pit->second)].timestamp, b, cs.timestamp, sd.timestamp);
          }
        }
      }
      row[a] = to_reference(b, cs_r, ego_r);
    }
    gin.future.push_back(std::move(row));
  }
  return gin;
}

CacheWriter build_sample(const nuscenes::Tables& t, const SampleSpec& spec, const config::DataConfig& d, json* meta) {
  const BevGrid grid = grid_of(d);
  const auto& ref = t.lidar[std::size_t(spec.back[0])];
  const auto cs_r = rigid_of(t.calibrations[std::size_t(ref.calibrated_sensor)]);
  const auto ego_r = rigid_of(t.ego_poses[std::size_t(ref.ego_pose)]);
  auto to_ref = [&](const nuscenes::SampleData& s) {
    return geometry::sweep_to_reference(rigid_of(t.calibrations[std::size_t(s.calibrated_sensor)]),
                                        rigid_of(t.ego_poses[std::size_t(s.ego_pose)]), cs_r, ego_r);
  };
  SampleRecord rec;

  // 1. Input frames, oldest first: [M]'s order of operations (transform, close removal, strict crop).
  std::vector<float> current;  // the reference sweep's kept points, for the GT
  for (int f = 0; f < d.num_frames; ++f) {
    const int b = (d.num_frames - 1 - f) * d.frame_stride;
    if (b >= int(spec.back.size())) throw InputError("data.num_frames x data.frame_stride reaches past the selected back sweeps");
    std::vector<float> kept = synced_points(t, spec.back[std::size_t(b)], spec.back[0], grid, nullptr);
    append_frame_voxels(rec, kept, grid);
    if (f == d.num_frames - 1) current = std::move(kept);
  }

  // 2. GT motion from the reference sample's boxes.
  const auto& sample = t.samples[std::size_t(spec.sample)];
  const GtInput gin = gt_input_for(t, spec, current, d.future_sweeps);
  const int steps = int(gin.future.size());
  GtResult gt = compute_gt(gin, grid);
  const std::size_t overlap_kept = gt.overlap_kept;
  store_gt(rec, std::move(gt), steps);

  // 3. The weak frames: previous, current and next keyframe.
  const std::array<std::string, 3> frames{sample.prev, sample.token, sample.next};
  std::array<std::uint8_t, 256> fgbg{};
  bool have_fgbg = false;
  if (!t.lidarseg.empty()) {
    std::vector<std::pair<std::string, int>> cats;
    for (const auto& c : t.categories)
      if (c.index >= 0) cats.emplace_back(c.name, c.index);
    if (!cats.empty()) fgbg = fgbg_lookup(cats, (t.root / t.version / "category.json").string()), have_fgbg = true;
  }
  const auto& gopt = d.ground;
  for (std::size_t slot = 0; slot < 3; ++slot) {
    const std::string& token = frames[slot];
    SampleFrame& fr = rec.frames[slot];
    auto sit = t.sample_index.find(token);
    if (!token.empty() && sit != t.sample_index.end() && t.samples[std::size_t(sit->second)].lidar >= 0) {
      const auto& sd = t.lidar[std::size_t(t.samples[std::size_t(sit->second)].lidar)];
      PointCloud c = read_pcd_bin(t.root / sd.filename);
      const std::size_t n = c.size();
      std::vector<std::uint8_t> raw_lab(n, 0);
      auto lit = t.lidarseg.find(sd.token);
      const bool labelled = have_fgbg && lit != t.lidarseg.end();
      if (labelled) {
        const auto cls = read_lidarseg(t.root / lit->second, n);
        for (std::size_t i = 0; i < n; ++i) raw_lab[i] = fgbg[cls[i]];
      }
      const auto ranks = annotation_ranks(n, sd.token, std::uint64_t(d.annotation_seed));
      auto g = gopt;
      g.seed = ground_seed(sd.token);
      const auto gr = geometry::segment(c.xyz.data(), n, g, 1);
      std::vector<char> own_close(n);
      for (std::size_t i = 0; i < n; ++i) own_close[i] = is_close_point(c.xyz[3 * i], c.xyz[3 * i + 1]);
      geometry::transform_points(to_ref(sd), c.xyz.data(), n, c.xyz.data());
      for (std::size_t i = 0; i < n; ++i) {
        const float x = c.xyz[3 * i], y = c.xyz[3 * i + 1], z = c.xyz[3 * i + 2];
        const bool close = d.legacy_close_removal ? is_close_point(x, y) : own_close[i];
        if (close || !grid.contains(x, y, z)) continue;
        fr.xyz.insert(fr.xyz.end(), {x, y, z});
        fr.fgbg.push_back(raw_lab[i]);
        fr.rank.push_back(ranks[i]);
        fr.ground.push_back(gr.mask[i]);
      }
      fr.present = true, fr.token = sd.token, fr.n_raw = std::int64_t(n), fr.labelled = labelled;
      fr.ground_found = gr.found, fr.timestamp = sd.timestamp;
    }
  }
  CacheWriter w;
  const json frames_meta = add_sample(w, rec);
  if (meta) {
    *meta = json{{"name", spec.name},   {"split", spec.split},     {"scene", spec.scene},
                 {"k", spec.k},         {"sample_token", sample.token}, {"lidar_token", ref.token},
                 {"timestamp", ref.timestamp}, {"frames", frames_meta}, {"gt_steps", steps},
                 {"gt_overlap_kept", overlap_kept}};
  }
  return w;
}

namespace {

json manifest_json(const std::string& hash, const config::DataConfig& d, const PrepareOptions& o, const std::string& state,
                   const std::map<std::string, std::vector<SampleJob>>& specs) {
  json splits = json::object();
  for (const auto& [name, list] : specs) {
    json rows = json::array();
    for (const auto& s : list) rows.push_back({{"name", s.name}, {"scene", s.scene}, {"k", s.k}, {"file", "samples/" + s.name + ".mlc"}});
    splits[name] = rows;
  }
  const json dc = config::to_json(d, false);
  return json{{"format", kCacheFormatVersion}, {"config_hash", hash}, {"data_config", dc},
              {"dataset", {{"root", fs::absolute(o.dataset).string()}, {"version", o.version}}},
              {"state", state}, {"splits", splits}};
}

}  // namespace

PrepareSummary run_prepare(const PrepareOptions& opt, const std::string& hash,
                           const std::map<std::string, std::vector<SampleJob>>& specs, const BuildSample& build) {
  const auto start = std::chrono::steady_clock::now();
  PrepareSummary sum;
  sum.hash = hash;
  const fs::path manifest = opt.out / "manifest.json";
  if (fs::exists(manifest)) {
    json m;
    try {
      m = json::parse(read_file(manifest));
    } catch (const json::exception& e) {
      throw InputError(manifest.string() + ": unreadable manifest (" + e.what() + ")");
    }
    const std::string other = m.is_object() && m.contains("config_hash") && m["config_hash"].is_string() ? m["config_hash"].get<std::string>() : "";
    if (other != hash) {
      throw InputError(opt.out.string() + ": cache of another data config (hash " + other.substr(0, 12) + ", this config " +
                       hash.substr(0, 12) + "); use another --out or delete the folder");
    }
  } else if (fs::exists(opt.out) && !fs::is_empty(opt.out)) {
    throw InputError(opt.out.string() + ": not empty and not a motionlab cache (no manifest.json)");
  }
  std::vector<const SampleJob*> all;
  for (const auto& [name, list] : specs) {
    sum.per_split[name] = list.size();
    for (const auto& s : list) all.push_back(&s);
  }
  fs::create_directories(opt.out / "samples");
  // Temp files of a killed prepare (SIGKILL, a crash): their writers are gone, so they go (a prepare
  // running beside this one keeps its own).
  if (const int n = remove_stale_temp_files(opt.out / "samples", true) + remove_stale_temp_files(opt.out, true))
    spdlog::info("{}: removed {} temp file(s) of a killed prepare", opt.out.string(), n);
  write_file_atomic(manifest, manifest_json(hash, opt.data, opt, "building", specs).dump(1));

  std::unique_ptr<Progress> progress;
  if (opt.progress) {
    ProgressOptions po;
    po.unit = "samples";
    progress = std::make_unique<Progress>("prepare", std::int64_t(all.size()), po);
  }
  std::atomic<std::size_t> built{0}, reused{0}, overlap_kept{0};
  parallel_for(all.size(), ThreadBudget::resolve(opt.threads).total, [&](std::size_t i) {
    // SIGTERM / SIGINT: stop between samples; every entry written is whole, the manifest says "building",
    // and the next prepare builds the rest.
    throw_if_stopped("data prepare: " + std::to_string(built + reused) + " of " + std::to_string(all.size()) +
                     " samples ready in " + opt.out.string() + "; run it again to build the rest");
    const SampleJob& s = *all[i];
    const fs::path file = opt.out / "samples" / (s.name + ".mlc");
    bool ok = false;
    if (fs::exists(file)) {
      try {
        auto f = CacheFile::open(file, hash, true);
        ok = f.meta().value("split", "") == s.split;
      } catch (const InputError& e) {
        spdlog::warn("{}: rebuilding ({})", file.string(), e.what());
      }
    }
    if (ok) {
      ++reused;
    } else {
      json meta;
      const CacheWriter w = build(s, &meta);
      w.write(file, hash, meta);
      overlap_kept += meta.value("gt_overlap_kept", std::size_t(0));
      ++built;
    }
    if (progress) progress->advance();
  });
  if (progress) progress->finish();
  write_file_atomic(manifest, manifest_json(hash, opt.data, opt, "complete", specs).dump(1));
  sum.samples = all.size();
  sum.built = built, sum.reused = reused, sum.overlap_kept = overlap_kept;
  sum.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return sum;
}

PrepareSummary prepare_cache(const PrepareOptions& opt) {
  PrepareOptions o = opt;
  o.version = opt.version.empty() ? opt.data.version : opt.version;
  if (opt.data.format == "waymo") return waymo::prepare_waymo_cache(o);
  const std::string hash = data_config_hash(opt.data, opt.dataset, o.version);
  const auto tables = nuscenes::load_tables(opt.dataset, o.version);
  const auto splits = read_splits(splits_file_for(opt.dataset, o.version));
  std::map<std::string, std::vector<SampleSpec>> specs;
  std::map<std::string, std::vector<SampleJob>> jobs;
  std::map<std::string, const SampleSpec*> by_name;
  for (const auto& s : opt.splits) specs[s] = select_samples(tables, splits, s);
  for (const auto& [name, list] : specs) {
    if (list.empty()) throw InputError(splits.source.string() + ": split '" + name + "' yields no samples");
    for (const auto& s : list) jobs[name].push_back(s), by_name[s.name] = &s;
  }
  return run_prepare(o, hash, jobs, [&](const SampleJob& job, json* meta) {
    return build_sample(tables, *by_name.at(job.name), opt.data, meta);
  });
}

const std::vector<CacheEntry>& CacheIndex::split(const std::string& name) const {
  auto it = splits.find(name);
  if (it == splits.end() || it->second.empty()) {
    throw InputError(root.string() + ": the cache has no samples for split '" + name + "'");
  }
  return it->second;
}

bool cache_ready(const fs::path& root, const std::string& hash) {
  std::error_code ec;
  if (!fs::is_regular_file(root / "manifest.json", ec)) return false;
  try {
    const json m = json::parse(read_file(root / "manifest.json"));
    return m.value("config_hash", "") == hash && m.value("state", "") == "complete";
  } catch (const std::exception&) {
    return false;
  }
}

CacheIndex open_cache(const fs::path& root, const std::string& expected_hash) {
  const fs::path manifest = root / "manifest.json";
  if (!fs::exists(manifest)) {
    throw InputError(root.string() + ": no sample cache here (run: motionlab data prepare)");
  }
  json m;
  try {
    m = json::parse(read_file(manifest));
  } catch (const json::exception& e) {
    throw InputError(manifest.string() + ": unreadable manifest (" + e.what() + ")");
  }
  if (!m.is_object()) throw InputError(manifest.string() + ": not a cache manifest (expected a JSON object)");
  CacheIndex idx;
  idx.root = root;
  idx.hash = m.contains("config_hash") && m["config_hash"].is_string() ? m["config_hash"].get<std::string>() : "";
  if (!expected_hash.empty() && idx.hash != expected_hash) {
    throw InputError(root.string() + ": cache built with another data config (hash " + idx.hash.substr(0, 12) +
                     ", expected " + expected_hash.substr(0, 12) + ")");
  }
  if (m.value("state", "") != "complete") {
    throw InputError(root.string() + ": incomplete cache (an interrupted prepare; rerun motionlab data prepare)");
  }
  // A manifest is motionlab's own file, but a damaged or hand-edited one is bad input with its field named
  // (it once escaped as a JSON library exception), and an entry names a file inside the cache only.
  std::string field = "splits";
  try {
    idx.data_config = m.value("data_config", json::object());
    if (!m.contains("splits") || !m["splits"].is_object()) throw InputError(manifest.string() + ": splits: missing or not a mapping (rerun motionlab data prepare)");
    for (const auto& [name, rows] : m.at("splits").items()) {
      auto& list = idx.splits[name];
      std::size_t k = 0;
      for (const auto& r : rows) {
        field = "splits." + name + "[" + std::to_string(k++) + "]";
        const std::string file = r.at("file").get<std::string>();
        const fs::path rel = fs::path(file).lexically_normal();
        if (file.empty() || rel.is_absolute() || *rel.begin() == "..")
          throw InputError(manifest.string() + ": " + field + ".file: '" + one_line(file) + "' lies outside the cache folder");
        list.push_back({r.at("name").get<std::string>(), name, r.at("scene").get<int>(), r.at("k").get<int>(), root / rel});
      }
    }
  } catch (const json::exception& e) {
    throw InputError(manifest.string() + ": " + field + ": malformed manifest (" + e.what() + "); rerun motionlab data prepare");
  }
  return idx;
}

}  // namespace motionlab::data
