#include "data/nuscenes/check.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>

#include "core/error.hpp"
#include "core/progress.hpp"
#include "core/threads.hpp"
#include "data/labels.hpp"
#include "data/nuscenes/tables.hpp"
#include "data/splits.hpp"
#include "data/pointcloud.hpp"
#include "geometry/ground.hpp"

namespace fs = std::filesystem;

namespace motionlab::data::nuscenes {

std::string detect_version(const fs::path& root) {
  if (!fs::is_directory(root)) throw InputError(root.string() + ": no such dataset folder");
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(root)) {
    if (e.is_directory() && fs::exists(e.path() / "scene.json")) found.push_back(e.path().filename().string());
  }
  std::sort(found.begin(), found.end());
  if (found.empty()) throw InputError(root.string() + ": no table folder (a subfolder with scene.json)");
  if (found.size() > 1) {
    std::string all;
    for (auto& f : found) all += (all.empty() ? "" : ", ") + f;
    throw InputError(root.string() + ": several table folders (" + all + "); pass --version");
  }
  return found[0];
}

namespace {

class Problems {
 public:
  void add(const std::string& p) {
    std::lock_guard<std::mutex> lock(mu_);
    ++count_;
    if (first_.size() < 10) first_.push_back(p);
  }
  std::size_t count() const { return count_; }
  const std::vector<std::string>& first() const { return first_; }

 private:
  std::mutex mu_;
  std::size_t count_ = 0;
  std::vector<std::string> first_;
};

std::string pct(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f%%", 100.0 * x);
  return b;
}

}  // namespace

GroundShareCounts ground_share_counts(const float* xyz, std::size_t n) {
  const geometry::GroundOptions go;
  const auto g = geometry::segment(xyz, n, go, 1);
  GroundShareCounts c;
  for (std::size_t i = 0; i < n; ++i) {
    const float* p = xyz + 3 * i;
    const std::size_t gi = g.mask[i];
    c.points[0] += 1, c.ground[0] += gi;
    if (std::abs(p[0]) < go.close && std::abs(p[1]) < go.close) continue;
    c.points[1] += 1, c.ground[1] += gi;
    if (p[0] > go.x_range[0] && p[0] < go.x_range[1] && p[1] > go.y_range[0] && p[1] < go.y_range[1] &&
        p[2] > go.z_range[0] && p[2] < go.z_range[1])
      c.points[2] += 1, c.ground[2] += gi;
  }
  return c;
}

CheckReport check_dataset(const CheckOptions& opt) {
  CheckReport rep;
  rep.version = opt.version.empty() ? detect_version(opt.root) : opt.version;
  Problems problems;
  Tables t;
  try {
    t = load_tables(opt.root, rep.version);
  } catch (const InputError& e) {
    rep.problems = {e.what()};
    rep.problem_count = 1;
    return rep;
  }
  const fs::path tables = opt.root / rep.version;
  const std::string sd_file = (tables / "sample_data.json").string();

  // Chains: prev/next reciprocal, timestamps increasing, keyframes tied to their sample.
  for (std::size_t i = 0; i < t.lidar.size(); ++i) {
    const SampleData& s = t.lidar[i];
    if (s.next_index >= 0) {
      const SampleData& n = t.lidar[std::size_t(s.next_index)];
      if (n.prev != s.token) problems.add(sd_file + ": " + s.token + ".next = " + n.token + " but its prev is '" + n.prev + "'");
      if (n.timestamp <= s.timestamp) problems.add(sd_file + ": sweep chain not ordered in time at " + s.token);
    }
    if (s.is_key_frame && s.sample >= 0 && t.samples[std::size_t(s.sample)].lidar != int(i)) {
      problems.add(sd_file + ": keyframe " + s.token + " is not its sample's LIDAR_TOP keyframe");
    }
  }
  for (const Sample& s : t.samples) {
    if (s.lidar < 0) problems.add((tables / "sample.json").string() + ": sample " + s.token + " has no LIDAR_TOP keyframe");
    if (!s.next.empty()) {
      auto it = t.sample_index.find(s.next);
      if (it != t.sample_index.end()) {
        const Sample& n = t.samples[std::size_t(it->second)];
        if (n.prev != s.token) problems.add((tables / "sample.json").string() + ": sample " + s.token + ".next/prev not reciprocal");
        if (n.timestamp <= s.timestamp) problems.add((tables / "sample.json").string() + ": samples not ordered in time at " + s.token);
      }
    }
  }
  // Category indices of the lidarseg release, for the label range check and the fractions.
  int max_index = -1;
  std::vector<std::pair<std::string, int>> cats;
  for (const Category& c : t.categories) {
    max_index = std::max(max_index, c.index);
    if (c.index >= 0) cats.emplace_back(c.name, c.index);
  }
  std::array<std::uint8_t, 256> group{};  // 0 other, 1 ground, 2 structure, 3 foreground
  if (!cats.empty()) {
    const auto fgbg = fgbg_lookup(cats, (tables / "category.json").string());
    for (const auto& [name, idx] : cats) {
      if (fgbg[std::size_t(idx)] == kFg) group[std::size_t(idx)] = 3;
      else if (name.rfind("flat.", 0) == 0) group[std::size_t(idx)] = 1;
      else if (name.rfind("static.", 0) == 0) group[std::size_t(idx)] = 2;
    }
  }

  // Files: every sweep's point file (size only), every keyframe's labels (read).
  std::atomic<std::uint64_t> key_points{0}, counts[4] = {{0}, {0}, {0}, {0}}, seg_keyframes{0};
  std::atomic<std::size_t> key_n{0};
  std::unique_ptr<Progress> progress;
  if (opt.progress && t.lidar.size() > 2000) {
    ProgressOptions po;
    po.unit = "sweeps";
    progress = std::make_unique<Progress>("check", std::int64_t(t.lidar.size()), po);
  }
  parallel_for(t.lidar.size(), ThreadBudget::resolve(opt.threads).total, [&](std::size_t i) {
    const SampleData& s = t.lidar[i];
    const fs::path file = opt.root / s.filename;
    std::error_code ec;
    const auto size = fs::file_size(file, ec);
    if (progress) progress->advance();
    if (ec) return problems.add(file.string() + ": missing point file (sample_data " + s.token + ")");
    if (size % 20 != 0) return problems.add(file.string() + ": " + std::to_string(size) + " bytes is not a whole number of 20-byte points");
    if (size == 0) problems.add(file.string() + ": empty sweep");
    const std::size_t n = size / 20;
    if (!s.is_key_frame) return;
    key_points += n;
    ++key_n;
    auto it = t.lidarseg.find(s.token);
    if (it == t.lidarseg.end()) return;
    try {
      const auto labels = read_lidarseg(opt.root / it->second, n);
      std::uint64_t local[4] = {0, 0, 0, 0};
      for (auto l : labels) {
        if (int(l) > max_index) {
          problems.add((opt.root / it->second).string() + ": label " + std::to_string(int(l)) + " out of range (max " + std::to_string(max_index) + ")");
          return;
        }
        ++local[group[l]];
      }
      for (int g = 0; g < 4; ++g) counts[g] += local[g];
      ++seg_keyframes;
    } catch (const InputError& e) {
      problems.add(e.what());
    }
  });
  if (progress) progress->finish();

  // Ground share by the paper's RANSAC on evenly spaced keyframes.
  std::vector<std::size_t> keys;
  for (std::size_t i = 0; i < t.lidar.size(); ++i)
    if (t.lidar[i].is_key_frame) keys.push_back(i);
  std::vector<std::size_t> picked;
  const std::size_t want = std::min(keys.size(), std::size_t(std::max(0, opt.ground_keyframes)));
  for (std::size_t k = 0; k < want; ++k) picked.push_back(keys[k * keys.size() / want]);
  std::vector<GroundShareCounts> per(picked.size());
  parallel_for(picked.size(), ThreadBudget::resolve(opt.threads).total, [&](std::size_t k) {
    try {
      const PointCloud cloud = read_pcd_bin(opt.root / t.lidar[picked[k]].filename);
      if (cloud.size() > 0) per[k] = ground_share_counts(cloud.xyz.data(), cloud.size());
    } catch (const InputError&) {
      // Reported by the file pass above (missing or malformed point file).
    }
  });
  std::vector<double> shares[3];
  double ng_sum = 0;
  for (const GroundShareCounts& c : per) {
    if (c.points[0] == 0) continue;
    for (int v = 0; v < 3; ++v) shares[v].push_back(c.share(v));
    ng_sum += double(c.points[1] - c.ground[1]);
  }
  if (!shares[0].empty()) {
    rep.ransac_keyframes = shares[0].size();
    rep.ransac_nonground_points = ng_sum / double(shares[0].size());
    for (int v = 0; v < 3; ++v) {
      auto& x = shares[v];
      double sum = 0;
      for (double y : x) sum += y;
      GroundShare& out = rep.ransac_share[v];
      out.mean = sum / double(x.size());
      std::sort(x.begin(), x.end());
      out.p10 = x[(x.size() - 1) / 10];
      out.p90 = x[(x.size() - 1) * 9 / 10];
    }
  }

  // Instances by class and speed group, from box motion between consecutive keyframes.
  std::map<std::string, std::string> scene_split;
  try {
    const Splits sp = read_splits(splits_file_for(opt.root, rep.version));
    for (const auto& [name, idx] : sp.scenes)
      for (int i : idx)
        if (i < int(t.scenes.size())) scene_split[t.scenes[std::size_t(i)].token] = name;
  } catch (const InputError&) {
  }
  struct Groups {
    std::size_t st = 0, slow = 0, fast = 0;
  };
  std::map<std::string, Groups> by_class;
  std::map<std::string, Groups> by_split;
  std::unordered_map<std::string, int> ann_index;
  for (std::size_t i = 0; i < t.annotations.size(); ++i) ann_index[t.annotations[i].token] = int(i);
  for (const Annotation& a : t.annotations) {
    if (a.next.empty()) continue;
    auto it = ann_index.find(a.next);
    if (it == ann_index.end()) continue;
    const Annotation& b = t.annotations[std::size_t(it->second)];
    const auto sa = t.sample_index.find(a.sample_token), sb = t.sample_index.find(b.sample_token);
    if (sa == t.sample_index.end() || sb == t.sample_index.end()) continue;
    const double dt = 1e-6 * double(t.samples[std::size_t(sb->second)].timestamp - t.samples[std::size_t(sa->second)].timestamp);
    if (dt <= 0) continue;
    const double v = std::hypot(b.translation[0] - a.translation[0], b.translation[1] - a.translation[1]) / dt;
    Groups& g = by_class[t.category_name(a)];
    Groups& h = by_split[scene_split.count(t.samples[std::size_t(sa->second)].scene_token)
                             ? scene_split[t.samples[std::size_t(sa->second)].scene_token]
                             : "(no split)"];
    for (Groups* x : {&g, &h}) (v < 0.1 ? x->st : v <= 5.0 ? x->slow : x->fast)++;
  }

  rep.keyframes = key_n.load();
  rep.sweeps = t.lidar.size();
  rep.annotations = t.annotations.size();
  const std::uint64_t labelled = counts[0] + counts[1] + counts[2] + counts[3];
  if (rep.keyframes) rep.points_per_keyframe = double(key_points.load()) / double(rep.keyframes);
  if (labelled) {
    rep.ground_fraction = double(counts[1]) / double(labelled);
    rep.structure_fraction = double(counts[2]) / double(labelled);
    rep.foreground_fraction = double(counts[3]) / double(labelled);
  }
  std::ostringstream s;
  s << opt.root.string() << " (" << rep.version << "): " << t.scenes.size() << " scenes, " << t.samples.size()
    << " samples, " << rep.sweeps << " LIDAR_TOP sweeps (" << rep.keyframes << " keyframes), " << t.annotations.size()
    << " boxes, " << t.instances.size() << " instances";
  if (t.dangling_links) s << ", " << t.dangling_links << " chain links to rows not in the tables";
  s << "\n";
  char line[512];
  std::snprintf(line, sizeof line, "points per keyframe: %.0f\n", rep.points_per_keyframe);
  s << line;
  if (seg_keyframes.load()) {
    s << "lidarseg (" << seg_keyframes.load() << " keyframes): ground " << pct(rep.ground_fraction) << ", static structure "
      << pct(rep.structure_fraction) << ", foreground " << pct(rep.foreground_fraction) << ", other "
      << pct(labelled ? double(counts[0]) / double(labelled) : 0) << "\n";
  }
  if (rep.ransac_keyframes) {
    std::snprintf(line, sizeof line,
                  "ground by the paper's RANSAC (%zu keyframes; %.0f non-ground points per keyframe after close removal):\n",
                  rep.ransac_keyframes, rep.ransac_nonground_points);
    s << line;
    for (int v = 0; v < 3; ++v) {
      const GroundShare& g = rep.ransac_share[v];
      const RealRange& r = kRealGroundShare[v];
      const char* where = g.mean < r.lo ? "below" : g.mean > r.hi ? "above" : "inside";
      std::snprintf(line, sizeof line, "  %-34s %5.1f%% (p10 %4.1f%%, p90 %4.1f%%); real nuScenes %4.1f-%4.1f%%: %s\n",
                    r.what, 100 * g.mean, 100 * g.p10, 100 * g.p90, 100 * r.lo, 100 * r.hi, where);
      s << line;
    }
  }
  if (!by_class.empty()) {
    s << "box motion between consecutive keyframes (static < 0.1 m/s, slow <= 5 m/s, fast > 5 m/s):\n";
    std::snprintf(line, sizeof line, "  %-34s %8s %8s %8s\n", "class", "static", "slow", "fast");
    s << line;
    for (const auto& [name, g] : by_class) {
      std::snprintf(line, sizeof line, "  %-34s %8zu %8zu %8zu\n", name.c_str(), g.st, g.slow, g.fast);
      s << line;
    }
    for (const auto& [name, g] : by_split) {
      const double total = double(g.st + g.slow + g.fast), moving = double(g.slow + g.fast);
      std::snprintf(line, sizeof line, "  split %-28s %8zu %8zu %8zu   static %s of all, fast %s of moving\n",
                    name.c_str(), g.st, g.slow, g.fast, pct(total > 0 ? double(g.st) / total : 0).c_str(),
                    pct(moving > 0 ? double(g.fast) / moving : 0).c_str());
      s << line;
    }
  }
  rep.summary = s.str();
  rep.problems = problems.first();
  rep.problem_count = problems.count();
  return rep;
}

}  // namespace motionlab::data::nuscenes
