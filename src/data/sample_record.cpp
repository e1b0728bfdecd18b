#include "data/sample_record.hpp"

#include "core/error.hpp"

namespace motionlab::data {

namespace {

constexpr const char* kVoxels = "voxels";
constexpr const char* kVoxelCounts = "voxel_counts";
constexpr const char* kGtCells = "gt_cells";
constexpr const char* kGtDisp = "gt_disp";
constexpr const char* kGtValid = "gt_valid";
constexpr const char* kGtCat = "gt_cat";

std::string frame_array(int k, const char* what) { return std::string(kFrameKeys[std::size_t(k)]) + "_" + what; }

template <class T>
std::vector<T> copy_out(const CacheFile& f, const std::string& name, std::size_t expected, std::size_t per = 1) {
  const auto v = f.view<T>(name);
  if (v.size() != expected * per) {
    throw InputError(f.path().string() + ": array '" + name + "' holds " + std::to_string(v.size()) + " values, expected " +
                     std::to_string(expected * per));
  }
  return std::vector<T>(v.data, v.data + v.size());
}

}  // namespace

nlohmann::json add_sample(CacheWriter& w, const SampleRecord& r) {
  w.add(kVoxels, r.voxels, {std::int64_t(r.voxels.size() / 3), 3});
  w.add(kVoxelCounts, r.voxel_counts, {std::int64_t(r.voxel_counts.size())});
  const auto P = std::int64_t(r.gt.cell_count()), S = std::int64_t(r.gt.steps);
  w.add(kGtCells, r.gt.cells, {P, 2});
  w.add(kGtDisp, r.gt.disp, {S, P, 2});
  w.add(kGtValid, r.gt.valid, {S, P});
  w.add(kGtCat, r.gt.category, {P, 5});
  nlohmann::json frames = nlohmann::json::object();
  for (int k = 0; k < 3; ++k) {
    const SampleFrame& f = r.frames[std::size_t(k)];
    const auto M = std::int64_t(f.size());
    w.add(frame_array(k, "xyz"), f.xyz, {M, 3});
    w.add(frame_array(k, "fgbg"), f.fgbg, {M});
    w.add(frame_array(k, "rank"), f.rank, {M});
    w.add(frame_array(k, "ground"), f.ground, {M});
    frames[kFrameKeys[std::size_t(k)]] =
        f.present ? nlohmann::json{{"present", true}, {"token", f.token}, {"n_raw", f.n_raw}, {"labelled", f.labelled},
                                   {"ground_found", f.ground_found}, {"timestamp", f.timestamp}}
                  : nlohmann::json{{"present", false}};
  }
  return frames;
}

SampleRecord read_sample(const CacheFile& f, const SampleParts& parts) {
  SampleRecord r;
  const auto bad = [&f](const std::string& what) { return InputError(f.path().string() + ": " + what); };
  if (parts.voxels) {
    const auto counts = f.view<std::int32_t>(kVoxelCounts);
    r.voxel_counts.assign(counts.data, counts.data + counts.size());
    std::size_t total = 0;
    for (std::int32_t c : r.voxel_counts) {
      if (c < 0) throw bad("array 'voxel_counts' holds a negative count");
      total += std::size_t(c);
    }
    r.voxels = copy_out<std::uint16_t>(f, kVoxels, total, 3);
  }
  const auto cells = f.view<std::int16_t>(kGtCells);
  if (cells.shape.size() != 2 || cells.shape[1] != 2) throw bad("array 'gt_cells' is not (P, 2)");
  r.gt.cells.assign(cells.data, cells.data + cells.size());
  const std::size_t P = r.gt.cell_count();
  if (parts.gt_motion) {
    const auto disp = f.view<float>(kGtDisp);
    if (disp.shape.size() != 3) throw bad("array 'gt_disp' is not (S, P, 2)");
    r.gt.steps = int(disp.shape[0]);
    r.gt.disp = copy_out<float>(f, kGtDisp, std::size_t(r.gt.steps) * P, 2);
    r.gt.valid = copy_out<std::uint8_t>(f, kGtValid, std::size_t(r.gt.steps) * P);
    r.gt.category = copy_out<float>(f, kGtCat, P, 5);
  }
  const nlohmann::json& frames = f.meta().contains("frames") ? f.meta()["frames"] : nlohmann::json::object();
  for (int k = 0; k < 3; ++k) {
    SampleFrame& fr = r.frames[std::size_t(k)];
    const char* key = kFrameKeys[std::size_t(k)];
    if (!frames.contains(key)) throw bad(std::string("header field 'frames.") + key + "' missing");
    const auto& m = frames[key];
    fr.present = m.value("present", false);
    if (!fr.present) continue;
    fr.labelled = m.value("labelled", false);
    fr.ground_found = m.value("ground_found", false);
    fr.token = m.value("token", "");
    fr.n_raw = m.value("n_raw", std::int64_t(0));
    fr.timestamp = m.value("timestamp", std::int64_t(0));
    if (!parts.frame_points) continue;
    const auto xyz = f.view<float>(frame_array(k, "xyz"));
    const std::size_t M = xyz.size() / 3;
    fr.xyz = copy_out<float>(f, frame_array(k, "xyz"), M, 3);
    fr.fgbg = copy_out<std::uint8_t>(f, frame_array(k, "fgbg"), M);
    fr.rank = copy_out<std::uint32_t>(f, frame_array(k, "rank"), M);
    fr.ground = copy_out<std::uint8_t>(f, frame_array(k, "ground"), M);
  }
  return r;
}

}  // namespace motionlab::data
