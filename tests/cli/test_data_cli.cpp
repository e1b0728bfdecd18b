// `motionlab data synth | check` as a user runs them: the happy path, --overwrite, and refusals that
// leave nothing behind.
#include <gtest/gtest.h>

#include "core/fs.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::test;
namespace fs = std::filesystem;

TEST(CliData, SynthThenCheckThenOverwrite) {
  TempDir d;
  const auto out = (d / "ds").string();
  auto r = run_motionlab({"data", "synth", "--out", out, "--profile", "tiny", "--seed", "3"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("3 scenes, 303 sweeps (33 keyframes)"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(d / "ds/splits.txt"));
  EXPECT_TRUE(fs::exists(d / "ds/v1.0-synth/sample_data.json"));
  auto c = run_motionlab({"data", "check", "--dataset", out});
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_NE(c.out.find("ok: no problems found"), std::string::npos);
  EXPECT_NE(c.out.find("points per keyframe:"), std::string::npos);
  EXPECT_NE(c.out.find("vehicle.car"), std::string::npos);
  // A second run into the same folder is refused; the dataset stays intact.
  const auto before = read_file(d / "ds/v1.0-synth/ego_pose.json");
  r = run_motionlab({"data", "synth", "--out", out, "--profile", "tiny", "--seed", "4"});
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(r.err_lines().size(), 1u) << r.err;
  EXPECT_NE(r.err.find("not empty (use --overwrite"), std::string::npos);
  EXPECT_EQ(read_file(d / "ds/v1.0-synth/ego_pose.json"), before);
  r = run_motionlab({"data", "synth", "--out", out, "--profile", "tiny", "--seed", "4", "--overwrite"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(read_file(d / "ds/v1.0-synth/ego_pose.json"), before);
  for (const auto& e : fs::directory_iterator(d.path())) EXPECT_EQ(e.path().filename(), "ds");  // no temp folders left
}

TEST(CliData, SynthRefusesBadRequests) {
  TempDir d;
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"data", "synth", "--out", (d / "a").string(), "--profile", "huge"},
           {"data", "synth", "--out", (d / "a").string(), "--scenes", "99999999"},
           {"data", "synth", "--out", "/proc/motionlab-cannot-write-here/ds", "--profile", "tiny"},
           {"data", "synth", "--out", (d / "a").string(), "--format", "kitti"},
           {"data", "synth", "--out", "/proc/motionlab-cannot-write-here/ds", "--profile", "tiny", "--format", "waymo"},
       }) {
    const auto r = run_motionlab(args);
    EXPECT_EQ(r.exit_code, 2) << args[4];
    EXPECT_EQ(r.err_lines().size(), 1u) << r.err;
  }
  EXPECT_TRUE(d.listing().empty());
  const auto c = run_motionlab({"data", "check", "--dataset", (d / "none").string()});
  EXPECT_EQ(c.exit_code, 2);
  EXPECT_NE(c.err.find("no such dataset folder"), std::string::npos);
}

TEST(CliData, WaymoDescribesTheRealSegmentAndDecodesRangeImages) {
  const auto real = test_data_dir() / "real/mmdet3d-waymo/waymo_format/validation/val.tfrecord";
  auto r = run_motionlab({"data", "waymo", real.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("val.tfrecord: 1 frames"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("context 1071392229495085036_1844_790_1864_790: lidars FRONT (uniform beams), REAR (uniform beams), "
                       "SIDE_LEFT (uniform beams), SIDE_RIGHT (uniform beams), TOP (64 beams)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("frame 0: t +0.000 s, pose (2759.81, 3673.55, 21.98) yaw -0.174, range images: none, 18 labels (sign 17, vehicle 1)"),
            std::string::npos)
      << r.out;
  // A two-frame segment with 4 x 8 TOP and FRONT range images (the fuzz seed, without its mode byte): 26 of
  // the 32 pixels of each have a range > 0; TOP's second return is not read.
  TempDir d;
  d.write("seg.tfrecord", read_file(source_dir() / "tests/fuzz/corpus/waymo_frame/synthetic_file").substr(1));
  r = run_motionlab({"data", "waymo", "--points", (d / "seg.tfrecord").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("seg.tfrecord: 2 frames"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frame 1: t +0.000 s, pose (100.00, 50.00, 1.00) yaw 0.100, range images: FRONT, TOP, 1 labels (vehicle 1)"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("  points: 52 in all: TOP 26 (0 in no-label zones), FRONT 26 (0 in no-label zones)"), std::string::npos) << r.out;
}

TEST(CliData, SynthWritesWaymoSegmentsThatTheReaderDecodes) {
  TempDir d;
  const auto out = d / "wds";
  auto r = run_motionlab({"data", "synth", "--format", "waymo", "--profile", "tiny", "--out", out.string(), "--seed", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("3 Waymo segments, 153 frames"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("splits: train 1, val 1, test 1 scenes"), std::string::npos) << r.out;
  const auto test_segment = out / "validation/segment-2_0003_synth_with_camera_labels.tfrecord";
  ASSERT_TRUE(fs::exists(out / "training/segment-2_0001_synth_with_camera_labels.tfrecord"));
  ASSERT_TRUE(fs::exists(test_segment));
  EXPECT_NE(read_file(out / "splits.txt").find("\ntrain: 0\nval: 1\ntest: 2\n"), std::string::npos);
  r = run_motionlab({"data", "waymo", "--points", test_segment.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(": 51 frames\ncontext 2_0003_synth: lidars TOP (64 beams)\nframe 0: t +0.000 s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frame 50: t +5.000 s"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  points: "), std::string::npos) << r.out;
  // `data check` reads every record, frame and range image of the folder.
  r = run_motionlab({"data", "check", "--dataset", out.string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("3 Waymo segments (training 2, validation 1), 153 frames, 12 samples"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("points per frame: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ok: no problems found"), std::string::npos) << r.out;
  // Same seed, same bytes.
  r = run_motionlab({"data", "synth", "--format", "waymo", "--profile", "tiny", "--out", (d / "again").string(), "--seed", "2"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(read_file(d / "again/validation/segment-2_0003_synth_with_camera_labels.tfrecord"), read_file(test_segment));
  // One flipped byte: a problem naming the file and record, exit 2.
  std::string bytes = read_file(test_segment);
  bytes[bytes.size() / 2] ^= 0x10;
  write_file_atomic(test_segment, bytes);
  r = run_motionlab({"data", "check", "--dataset", out.string()});
  EXPECT_EQ(r.exit_code, 2);
  ASSERT_EQ(r.err_lines().size(), 1u) << r.err;
  EXPECT_NE(r.err.find("1 problem(s), the first: " + test_segment.string() + ": record "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("data CRC mismatch"), std::string::npos) << r.err;
}
