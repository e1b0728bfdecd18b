// One sample of the sample cache as typed data: what `data prepare` writes and training reads. The array
// names and the per-frame header fields are spelled here alone; both sides go through add_sample and
// read_sample, so the file contract cannot drift between the writer and the reader.
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "data/cache.hpp"

namespace motionlab::data {

// The three keyframes of the weak supervision, in this order: -0.5 s, 0 s (the sample), +0.5 s.
enum FrameSlot : int { kPrevFrame = 0, kCurFrame = 1, kNextFrame = 2 };
inline constexpr std::array<const char*, 3> kFrameKeys = {"prev", "cur", "next"};

struct SampleFrame {
  bool present = false, labelled = false, ground_found = false;
  std::string token;              // the lidar sample_data token (annotation and ground seeds derive from it)
  std::int64_t n_raw = 0;         // points in the file before the crop (the annotation ratio counts these)
  std::int64_t timestamp = 0;
  std::vector<float> xyz;            // (M, 3) in the reference frame, inside the grid
  std::vector<std::uint8_t> fgbg;    // (M) 0 unlabelled, 1 BG, 2 FG
  std::vector<std::uint32_t> rank;   // (M) annotation rank in the sweep: annotated at ratio r iff rank < count(r)
  std::vector<std::uint8_t> ground;  // (M) 1 = ground by the data config's segmenter
  std::size_t size() const { return fgbg.size(); }
};

// GT motion of the non-empty cells of the reference sweep.
struct SampleGt {
  int steps = 0;                    // future sweeps S
  std::vector<std::int16_t> cells;  // (P, 2) cell (i, j), sorted
  std::vector<float> disp;          // (S, P, 2) metres
  std::vector<std::uint8_t> valid;  // (S, P)
  std::vector<float> category;      // (P, 5) soft category map
  std::size_t cell_count() const { return cells.size() / 2; }
};

struct SampleRecord {
  std::vector<std::uint16_t> voxels;       // (V, 3) occupied (i, j, k), input frames oldest first
  std::vector<std::int32_t> voxel_counts;  // (T) voxels of each input frame
  SampleGt gt;
  std::array<SampleFrame, 3> frames;
};

// Adds the record's arrays to `w`; returns the "frames" header object the file's meta must carry.
nlohmann::json add_sample(CacheWriter& w, const SampleRecord& r);

// What read_sample copies out of the mapped file (the cell list of the GT is always read).
struct SampleParts {
  bool voxels = true;
  bool frame_points = true;  // the keyframes' arrays (the header fields are always read)
  bool gt_motion = true;     // disp, valid, category
  static SampleParts headers() { return {false, false, false}; }  // the frames' header fields alone
};
// InputError naming the file for a missing array or a shape that does not match the header.
SampleRecord read_sample(const CacheFile& f, const SampleParts& parts = {});

}  // namespace motionlab::data
