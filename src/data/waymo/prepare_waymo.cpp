#include "data/waymo/prepare_waymo.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/sha256.hpp"
#include "data/bev.hpp"
#include "data/labels.hpp"
#include "data/sample_record.hpp"
#include "data/waymo/labels.hpp"
#include "data/waymo/range_image.hpp"
#include "data/waymo/tfrecord.hpp"
#include "geometry/ground.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::data::waymo {
namespace {

constexpr int kSampleStride = 10;     // a sample every 10 frames (1 s)
constexpr int kWeakOffset = 5;        // the weak frames are 5 frames (0.5 s) before and after
constexpr std::size_t kWeakCap = 50000;  // the annotation ratio counts at most this many points of a frame

// The frames of one segment without their range images: record offsets, poses, labels.
struct SegmentIndex {
  fs::path file;
  std::string stem;
  std::vector<std::uint64_t> offsets;
  std::vector<Eigen::Matrix4d> poses;
  std::vector<std::int64_t> timestamps;
  std::vector<std::vector<Label>> labels;
  int frames() const { return int(offsets.size()); }
};

Eigen::Matrix4d eigen(const Matrix4d& m) {
  Eigen::Matrix4d e;
  for (int i = 0; i < 16; ++i) e(i / 4, i % 4) = m[std::size_t(i)];
  return e;
}

SegmentIndex index_segment(const fs::path& file) {
  SegmentIndex s;
  s.file = file;
  s.stem = file.filename().string().substr(0, file.filename().string().find('.'));
  TfRecordReader reader(file);
  std::string record;
  std::uint64_t offset = reader.offset();
  while (reader.next(record)) {
    Frame f = parse_frame(record, reader.where());
    if (!f.has_pose) throw InputError(reader.where() + ": Frame.pose: missing");
    s.offsets.push_back(offset);
    s.poses.push_back(eigen(f.pose));
    s.timestamps.push_back(f.timestamp_micros);
    std::vector<Label> kept;
    for (auto& l : f.laser_labels)
      if (l.type != kTypeUnknown) kept.push_back(std::move(l));  // the public pipeline skips TYPE_UNKNOWN
    s.labels.push_back(std::move(kept));
    offset = reader.offset();
  }
  return s;
}

Frame read_frame(const SegmentIndex& s, int i, std::string* where) {
  TfRecordReader reader(s.file);
  reader.seek(s.offsets[std::size_t(i)], std::size_t(i));
  std::string record;
  if (!reader.next(record)) throw InputError(fmt::format("{}: record {}: missing (the file changed)", s.file.string(), i));
  *where = reader.where();
  return parse_frame(record, *where);
}

// Points of `xyz` (own vehicle frame) moved into the frame of the sample: T = pose_i^-1 pose_s in float64,
// applied to the float32 points.
void sync_points(std::vector<float>& xyz, const Eigen::Matrix4d& pose_s, const Eigen::Matrix4d& pose_i) {
  const Eigen::Matrix4d T = pose_i.inverse() * pose_s;
  for (std::size_t k = 0; k < xyz.size(); k += 3) {
    const Eigen::Vector3d p(xyz[k], xyz[k + 1], xyz[k + 2]);
    const Eigen::Vector3d q = T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
    xyz[k] = float(q.x()), xyz[k + 1] = float(q.y()), xyz[k + 2] = float(q.z());
  }
}

// The box of a label at frame i + j moved into frame i: centre by T, heading by T's yaw only.
GtBox box_in(const Box& b, const Eigen::Matrix4d& T) {
  Box moved = b;
  const Eigen::Vector3d c = T.topLeftCorner<3, 3>() * Eigen::Vector3d(b.center_x, b.center_y, b.center_z) + T.topRightCorner<3, 1>();
  moved.center_x = c.x(), moved.center_y = c.y(), moved.center_z = c.z();
  moved.heading = b.heading + std::atan2(T(1, 0), T(0, 0));
  return gt_box(moved);
}

CacheWriter build_waymo_sample(const SegmentIndex& seg, const SampleJob& job, int i, const config::DataConfig& d, json* meta) {
  const BevGrid grid = grid_of(d);
  const Eigen::Matrix4d& pose_i = seg.poses[std::size_t(i)];
  std::map<int, std::vector<float>> own;  // decoded frames (own vehicle frame), by frame index
  const auto points_of = [&](int f) -> const std::vector<float>& {
    auto it = own.find(f);
    if (it == own.end()) {
      std::string where;
      const Frame frame = read_frame(seg, f, &where);
      it = own.emplace(f, frame_xyz(frame, where)).first;
    }
    return it->second;
  };
  SampleRecord rec;

  // 1. Input frames, oldest first: sync, close removal, strict crop, occupancy.
  std::vector<float> current;
  for (int t = 0; t < d.num_frames; ++t) {
    const int f = i - (d.num_frames - 1 - t) * d.frame_stride;
    if (f < 0) throw InputError("data.num_frames x data.frame_stride reaches before the segment's first frame");
    std::vector<float> xyz = points_of(f);
    sync_points(xyz, seg.poses[std::size_t(f)], pose_i);
    std::vector<float> kept;
    kept.reserve(xyz.size());
    for (std::size_t k = 0; k < xyz.size(); k += 3)
      if (!is_close_point(xyz[k], xyz[k + 1]) && grid.contains(xyz[k], xyz[k + 1], xyz[k + 2]))
        kept.insert(kept.end(), {xyz[k], xyz[k + 1], xyz[k + 2]});
    append_frame_voxels(rec, kept, grid);
    if (t == d.num_frames - 1) current = std::move(kept);
  }

  // 2. GT motion: frame i's labels; each moved by its id's box at i + j, signs and vanished ids by zero.
  GtInput gin;
  gin.points = current.data();
  gin.n = current.size() / 3;
  const auto& labels = seg.labels[std::size_t(i)];
  for (const auto& l : labels) {
    gin.boxes.push_back(gt_box(l.box));
    gin.categories.push_back(motion_category(l.type));
  }
  const int steps = std::min(d.future_sweeps, seg.frames() - 1 - i);
  for (int j = 1; j <= steps; ++j) {
    const Eigen::Matrix4d T = pose_i.inverse() * seg.poses[std::size_t(i + j)];
    std::map<std::string, const Label*> later;
    for (const auto& l : seg.labels[std::size_t(i + j)]) later[l.id] = &l;
    std::vector<std::optional<GtBox>> row(labels.size());
    for (std::size_t a = 0; a < labels.size(); ++a) {
      const auto it = later.find(labels[a].id);
      row[a] = labels[a].type == kSign || it == later.end() ? gin.boxes[a] : box_in(it->second->box, T);
    }
    gin.future.push_back(std::move(row));
  }
  GtResult gt = compute_gt(gin, grid);
  const std::size_t overlap_kept = gt.overlap_kept;
  store_gt(rec, std::move(gt), steps);

  // 3. The weak frames i - 5, i, i + 5: FG / BG from their own boxes, ranks, ground, then into frame i.
  for (int slot = 0; slot < 3; ++slot) {
    const int f = i + (slot - 1) * kWeakOffset;
    SampleFrame& fr = rec.frames[std::size_t(slot)];
    if (f < 0 || f >= seg.frames()) continue;
    std::vector<float> xyz = points_of(f);
    const std::size_t n = xyz.size() / 3;
    std::vector<GtBox> boxes;
    std::vector<int> cats;
    for (const auto& l : seg.labels[std::size_t(f)]) boxes.push_back(gt_box(l.box)), cats.push_back(motion_category(l.type));
    const std::string token = fmt::format("{}_{:04d}", seg.stem, f);
    const auto ranks = annotation_ranks(n, token, std::uint64_t(d.annotation_seed));
    auto g = d.ground;
    g.seed = ground_seed(token);
    const auto gr = geometry::segment(xyz.data(), n, g, 1);
    std::vector<char> own_close(n);
    for (std::size_t k = 0; k < n; ++k) own_close[k] = is_close_point(xyz[k * 3], xyz[k * 3 + 1]);
    std::vector<std::uint8_t> fgbg(n, 1);
    for (std::size_t k = 0; k < n; ++k) {
      const Eigen::Vector3d p(xyz[k * 3], xyz[k * 3 + 1], xyz[k * 3 + 2]);
      int cat = 0;
      for (std::size_t b = 0; b < boxes.size(); ++b)
        if (box_contains(boxes[b], p)) cat = cats[b];  // later boxes overwrite earlier ones
      fgbg[k] = cat >= 1 && cat <= 3 ? 2 : 1;
    }
    sync_points(xyz, seg.poses[std::size_t(f)], pose_i);
    for (std::size_t k = 0; k < n; ++k) {
      const float x = xyz[k * 3], y = xyz[k * 3 + 1], z = xyz[k * 3 + 2];
      const bool close = d.legacy_close_removal ? is_close_point(x, y) : own_close[k];
      if (close || !grid.contains(x, y, z)) continue;
      fr.xyz.insert(fr.xyz.end(), {x, y, z});
      fr.fgbg.push_back(fgbg[k]);
      fr.rank.push_back(ranks[k]);
      fr.ground.push_back(gr.mask[k]);
    }
    fr.present = true, fr.labelled = true, fr.token = token;
    fr.n_raw = std::int64_t(std::min(n, kWeakCap));
    fr.ground_found = gr.found, fr.timestamp = seg.timestamps[std::size_t(f)];
  }
  CacheWriter w;
  const json frames_meta = add_sample(w, rec);
  if (meta) {
    const std::string token = fmt::format("{}_{:04d}", seg.stem, i);
    *meta = json{{"name", job.name},     {"split", job.split},  {"scene", job.scene},
                 {"k", job.k},           {"sample_token", token}, {"lidar_token", token},
                 {"timestamp", seg.timestamps[std::size_t(i)]}, {"frames", frames_meta}, {"gt_steps", steps},
                 {"gt_overlap_kept", overlap_kept}, {"segment", seg.stem}, {"frame", i}};
  }
  return w;
}

}  // namespace

std::vector<int> sample_frames(int frames) {
  std::vector<int> out;
  for (int i = kSampleStride; i <= frames - 11; i += kSampleStride) out.push_back(i);
  return out;
}

std::vector<float> frame_xyz(const Frame& frame, const std::string& where) {
  const WaymoPoints p = frame_points(frame, where);
  std::vector<float> xyz;
  xyz.reserve(p.xyz.size());
  for (std::size_t k = 0; k < p.size(); ++k)
    if (p.nlz[k] == -1.0f) xyz.insert(xyz.end(), {p.xyz[k * 3], p.xyz[k * 3 + 1], p.xyz[k * 3 + 2]});
  return xyz;
}

std::vector<fs::path> segment_files(const fs::path& root) {
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw InputError(root.string() + ": no such dataset folder");
  std::vector<fs::path> out;
  for (const char* sub : {"", "training", "validation"}) {
    std::vector<fs::path> here;
    const fs::path dir = root / sub;
    if (!fs::is_directory(dir, ec)) continue;
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.is_regular_file(ec) && e.path().extension() == ".tfrecord") here.push_back(e.path());
    std::sort(here.begin(), here.end());
    out.insert(out.end(), here.begin(), here.end());
  }
  if (out.empty()) throw InputError(root.string() + ": no Waymo segments (*.tfrecord under training/ or validation/)");
  return out;
}

Splits waymo_splits(const fs::path& root) {
  if (fs::exists(root / "splits.txt")) return read_splits(root / "splits.txt");
  const auto files = segment_files(root);
  Splits s;
  s.source = root;
  for (std::size_t k = 0; k < files.size(); ++k)
    s.scenes[files[k].parent_path().filename() == "validation" ? "test" : "train"].push_back(int(k));
  return s;
}

json waymo_fingerprint(const fs::path& root) {
  json segments = json::array();
  std::error_code ec;
  // A folder that is not there (yet) has no segments: its hash says so, and `data prepare` names the folder.
  if (!fs::is_directory(root, ec)) return json{{"segments", segments}};
  for (const auto& f : segment_files(root))
    segments.push_back({fs::relative(f, root).string(), fs::file_size(f, ec)});
  json j{{"segments", segments}};
  if (fs::exists(root / "splits.txt")) j["splits"] = sha256_hex(read_file(root / "splits.txt"));
  if (fs::exists(root / "synth.json")) j["synth"] = sha256_hex(read_file(root / "synth.json"));
  return j;
}

PrepareSummary prepare_waymo_cache(const PrepareOptions& opt) {
  const std::string hash = data_config_hash(opt.data, opt.dataset, opt.version);
  const auto files = segment_files(opt.dataset);
  const Splits splits = waymo_splits(opt.dataset);
  // Every segment a requested split names is indexed once (poses and labels; the range images stay on disk).
  std::map<int, SegmentIndex> index;
  std::map<std::string, std::vector<SampleJob>> jobs;
  std::map<std::string, std::pair<int, int>> where;  // sample name -> (segment, frame)
  for (const auto& split : opt.splits) {
    auto it = splits.scenes.find(split);
    if (it == splits.scenes.end() || it->second.empty())
      throw InputError(splits.source.string() + ": no '" + split + "' split" +
                       (fs::exists(opt.dataset / "splits.txt") ? "" : " (training/ is train, validation/ test; add splits.txt for a val split)"));
    for (const int s : it->second) {
      if (s < 0 || s >= int(files.size()))
        throw InputError(fmt::format("{}: {}: segment {} of {} (indices into the sorted segment files)", splits.source.string(), split, s, files.size()));
      if (!index.count(s)) index.emplace(s, index_segment(files[std::size_t(s)]));
      int k = 0;
      for (const int i : sample_frames(index.at(s).frames())) {
        SampleJob job;
        job.name = fmt::format("{}_{}", s, k);
        job.split = split, job.scene = s, job.k = k++;
        where[job.name] = {s, i};
        jobs[split].push_back(job);
      }
    }
    if (jobs[split].empty()) throw InputError(splits.source.string() + ": split '" + split + "' yields no samples (segments shorter than 21 frames)");
  }
  return run_prepare(opt, hash, jobs, [&](const SampleJob& job, json* meta) {
    const auto [s, i] = where.at(job.name);
    return build_waymo_sample(index.at(s), job, i, opt.data, meta);
  });
}

}  // namespace motionlab::data::waymo
