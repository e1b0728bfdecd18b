// The Waymo Open Dataset v1 reader (src/data/waymo): TFRecord framing and CRCs, the wire-format walker, the
// Frame fields of the real fixture (literal values from the spec, decoded there with an independent
// standard-library walker), range images to points against an independent double-precision computation,
// and every malformed input as one error line naming the file, record and field.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>

#include <fmt/format.h>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "data/bev.hpp"
#include "data/synth/lidar.hpp"
#include "data/synth/synth.hpp"
#include "data/synth/waymo_synth.hpp"
#include "data/waymo/frame.hpp"
#include "data/waymo/labels.hpp"
#include "data/waymo/prepare_waymo.hpp"
#include "data/waymo/range_image.hpp"
#include "data/waymo/tfrecord.hpp"
#include "data/waymo/wire.hpp"
#include "support/testing.hpp"

namespace motionlab::data::waymo {
namespace {

namespace fs = std::filesystem;

fs::path fixture(const std::string& rel) { return test::test_data_dir() / "real/mmdet3d-waymo" / rel; }

std::string val_tfrecord() { return read_file(fixture("waymo_format/validation/val.tfrecord")); }

// The message of the InputError `f` throws ("" if it throws nothing).
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::uint32_t u32_at(const std::string& s, std::size_t at) {
  std::uint32_t v;
  std::memcpy(&v, s.data() + at, 4);
  return v;
}

TEST(Waymo, Crc32cHasTheCastagnoliCheckValueAndTheTfRecordMask) {
  EXPECT_EQ(crc32c("123456789"), 0xE3069283u);
  EXPECT_EQ(crc32c(""), 0u);
  // Slicing-by-8 against the byte-wise definition on every length and alignment up to 40 bytes.
  std::string s;
  for (int i = 0; i < 40; ++i) s.push_back(static_cast<char>(i * 37 + 11));
  for (std::size_t off = 0; off < 8; ++off)
    for (std::size_t n = 0; off + n <= s.size(); ++n) {
      std::uint32_t c = 0xFFFFFFFFu;
      for (std::size_t i = off; i < off + n; ++i) {
        c ^= static_cast<unsigned char>(s[i]);
        for (int k = 0; k < 8; ++k) c = (c & 1) ? (c >> 1) ^ 0x82F63B78u : c >> 1;
      }
      ASSERT_EQ(crc32c(std::string_view(s).substr(off, n)), ~c) << off << " " << n;
    }
  const std::uint32_t c = 0x12345678u;
  EXPECT_EQ(mask_crc(c), ((c >> 15) | (c << 17)) + 0xA282EAD8u);
}

TEST(Waymo, TheRealFixtureIsOneRecordWithBothCrcsChecked) {
  const std::string bytes = val_tfrecord();
  ASSERT_EQ(bytes.size(), 8156u);
  const auto records = split_tfrecords(bytes, "val.tfrecord");
  ASSERT_EQ(records.size(), 1u);
  EXPECT_EQ(records[0].size(), 8140u);
  EXPECT_EQ(u32_at(bytes, 8), 0x5EB10811u);
  EXPECT_EQ(u32_at(bytes, 12 + 8140), 0x21D6D483u);

  // The streaming reader gives the same record.
  TfRecordReader reader(fixture("waymo_format/validation/val.tfrecord"));
  std::string record;
  ASSERT_TRUE(reader.next(record));
  EXPECT_EQ(record, std::string(records[0]));
  EXPECT_FALSE(reader.next(record));

  // Writing the record again gives the file's bytes.
  EXPECT_EQ(join_tfrecords({std::string(records[0])}), bytes);
}

TEST(Waymo, ABrokenFileIsOneErrorNamingTheFileRecordAndCheck) {
  const std::string good = val_tfrecord();
  const std::string two = good + good;
  std::string bad_data = two;
  bad_data[8156 + 100] ^= 0x01;  // a data byte of record 1
  EXPECT_EQ(error_of([&] { split_tfrecords(bad_data, "seg.tfrecord"); }),
            fmt::format("seg.tfrecord: record 1 (byte 8156): data CRC mismatch (stored 0x21D6D483, computed 0x{:08X})",
                        mask_crc(crc32c(std::string_view(bad_data).substr(8156 + 12, 8140)))));
  std::string bad_length = good;
  bad_length[0] ^= 0x01;
  EXPECT_NE(error_of([&] { split_tfrecords(bad_length, "seg.tfrecord"); }).find("seg.tfrecord: record 0 (byte 0): length CRC mismatch"),
            std::string::npos);
  EXPECT_NE(error_of([&] { split_tfrecords(good.substr(0, 5000), "seg.tfrecord"); })
                .find("seg.tfrecord: record 0 (byte 0): truncated record (length 8140 needs 8144 bytes, 4988 left)"),
            std::string::npos);
  EXPECT_NE(error_of([&] { split_tfrecords(good + good.substr(0, 7), "seg.tfrecord"); })
                .find("seg.tfrecord: record 1 (byte 8156): truncated header (7 of 12 bytes)"),
            std::string::npos);

  // The streaming reader: the same checks; a folder is refused at open.
  test::TempDir dir;
  const fs::path file = dir.path() / "seg.tfrecord";
  write_file_atomic(file, bad_data);
  TfRecordReader reader(file);
  std::string record;
  EXPECT_TRUE(reader.next(record));
  EXPECT_NE(error_of([&] { reader.next(record); }).find("record 1 (byte 8156): data CRC mismatch"), std::string::npos);
  EXPECT_NE(error_of([&] { TfRecordReader r(dir.path()); }), "");
}

TEST(Waymo, TheRealFrameDecodesToTheSpecValues) {
  const std::string bytes = val_tfrecord();
  const Frame f = parse_frame(split_tfrecords(bytes, "val.tfrecord")[0], "val.tfrecord: record 0");
  EXPECT_EQ(f.context_name, "1071392229495085036_1844_790_1864_790");
  EXPECT_EQ(f.timestamp_micros, 1507315488219118);
  ASSERT_TRUE(f.has_pose);
  EXPECT_NEAR(f.pose[3], 2759.81, 0.01);
  EXPECT_NEAR(f.pose[7], 3673.55, 0.01);
  EXPECT_NEAR(f.pose[11], 21.975, 0.001);
  EXPECT_NEAR(std::atan2(f.pose[4], f.pose[0]), -0.174, 0.001);
  EXPECT_DOUBLE_EQ(f.pose[15], 1.0);
  EXPECT_TRUE(f.lasers.empty());  // the fixture holds no range images

  // Calibrations, in the file's order, with the inclination rules of each.
  ASSERT_EQ(f.laser_calibrations.size(), 5u);
  const int order[] = {kFront, kRear, kSideLeft, kSideRight, kTop};
  const double yaw[] = {-0.0226, 3.1352, 1.5449, -1.5775, 2.5914};
  for (int i = 0; i < 5; ++i) {
    const auto& c = f.laser_calibrations[i];
    EXPECT_EQ(c.name, order[i]);
    ASSERT_TRUE(c.has_extrinsic);
    EXPECT_NEAR(std::atan2(c.extrinsic[4], c.extrinsic[0]), yaw[i], 1e-4) << laser_name(c.name);
    if (c.name != kTop) {
      EXPECT_TRUE(c.beam_inclinations.empty());
      EXPECT_NEAR(c.beam_inclination_min, -M_PI / 2, 1e-6);
      EXPECT_NEAR(c.beam_inclination_max, M_PI / 6, 1e-6);
    }
  }
  const LaserCalibration* top = f.calibration(kTop);
  ASSERT_NE(top, nullptr);
  ASSERT_EQ(top->beam_inclinations.size(), 64u);
  EXPECT_NEAR(top->beam_inclinations.front(), -0.307335, 1e-6);
  EXPECT_NEAR(top->beam_inclinations.back(), 0.040897, 1e-6);
  for (std::size_t i = 1; i < 64; ++i) EXPECT_LT(top->beam_inclinations[i - 1], top->beam_inclinations[i]);
  EXPECT_NEAR(top->beam_inclination_min, -0.312778, 1e-6);
  EXPECT_NEAR(top->beam_inclination_max, 0.042272, 1e-6);
  EXPECT_NEAR(top->extrinsic[3], 1.43, 1e-3);
  EXPECT_NEAR(top->extrinsic[7], 0.0, 1e-3);
  EXPECT_NEAR(top->extrinsic[11], 2.184, 1e-3);
  // Row 0 is the highest beam; a calibration without beams is uniform between min and max.
  const auto rows = row_inclinations(*top, 64);
  EXPECT_FLOAT_EQ(rows[0], static_cast<float>(top->beam_inclinations[63]));
  EXPECT_FLOAT_EQ(rows[63], static_cast<float>(top->beam_inclinations[0]));
  const auto uniform = row_inclinations(*f.calibration(kFront), 200);
  EXPECT_NEAR(uniform[199], -M_PI / 2 + 0.5 / 200 * (M_PI / 6 + M_PI / 2), 1e-6);
  EXPECT_NEAR(uniform[0], -M_PI / 2 + 199.5 / 200 * (M_PI / 6 + M_PI / 2), 1e-6);

  // Stats and labels: 17 signs and one vehicle.
  ASSERT_EQ(f.laser_object_counts.size(), 2u);
  int counted_vehicles = 0, counted_signs = 0;
  for (const auto& c : f.laser_object_counts) (c.type == kVehicle ? counted_vehicles : counted_signs) += c.count;
  EXPECT_EQ(counted_vehicles, 1);
  EXPECT_EQ(counted_signs, 17);
  ASSERT_EQ(f.laser_labels.size(), 18u);
  int signs = 0;
  const Label* vehicle = nullptr;
  for (const auto& l : f.laser_labels) {
    EXPECT_TRUE(l.has_box && l.has_metadata);
    EXPECT_EQ(l.metadata.speed_z, 0.0);  // the z fields are not set
    if (l.type == kSign) ++signs;
    if (l.type == kVehicle) vehicle = &l;
  }
  EXPECT_EQ(signs, 17);
  ASSERT_NE(vehicle, nullptr);
  EXPECT_EQ(vehicle->id, "ujRqHN24m6Y6mmrLi9Tsnw");
  EXPECT_NEAR(vehicle->box.center_x, 69.6826, 1e-4);
  EXPECT_NEAR(vehicle->box.center_y, 33.3350, 1e-4);
  EXPECT_NEAR(vehicle->box.center_z, 0.7762, 1e-4);
  EXPECT_NEAR(vehicle->box.length, 4.3604, 1e-4);
  EXPECT_NEAR(vehicle->box.width, 2.0088, 1e-4);
  EXPECT_NEAR(vehicle->box.height, 1.46, 1e-4);
  EXPECT_NEAR(vehicle->box.heading, -1.4788, 1e-4);
  EXPECT_EQ(vehicle->num_lidar_points_in_box, 15);
  EXPECT_NEAR(vehicle->metadata.speed_x, 0.0016, 1e-4);
  EXPECT_NEAR(vehicle->metadata.speed_y, -0.0611, 1e-4);
  EXPECT_EQ(motion_category(vehicle->type), 1);
  EXPECT_EQ(motion_category(kSign), 4);
  EXPECT_EQ(motion_category(kPedestrian), 2);
  EXPECT_EQ(motion_category(kCyclist), 3);
  EXPECT_EQ(motion_category(kTypeUnknown), 0);

  // What serialize_frame writes parses back to the same frame.
  const Frame again = parse_frame(serialize_frame(f), "again");
  EXPECT_EQ(again.context_name, f.context_name);
  EXPECT_EQ(again.pose, f.pose);
  ASSERT_EQ(again.laser_calibrations.size(), 5u);
  EXPECT_EQ(again.calibration(kTop)->beam_inclinations, top->beam_inclinations);
  ASSERT_EQ(again.laser_labels.size(), 18u);
  EXPECT_EQ(again.laser_labels[5].id, f.laser_labels[5].id);
  EXPECT_EQ(again.laser_labels[5].box.heading, f.laser_labels[5].box.heading);
}

// The kitti-format bins: 800 points x 6 float32 (x, y, z, intensity, elongation, timestamp).
std::vector<float> kitti_xyz(const std::string& name) {
  const std::string bytes = read_file(fixture("kitti_format/training/velodyne/" + name));
  EXPECT_EQ(bytes.size(), 800u * 6 * 4);
  std::vector<float> v(bytes.size() / 4);
  std::memcpy(v.data(), bytes.data(), bytes.size());
  std::vector<float> xyz;
  for (std::size_t i = 0; i < 800; ++i) xyz.insert(xyz.end(), {v[i * 6], v[i * 6 + 1], v[i * 6 + 2]});
  return xyz;
}

TEST(Waymo, TheFixturePointsFallInTheFixtureSignAndTheWaymoGrid) {
  const Frame f = parse_frame(split_tfrecords(val_tfrecord(), "val.tfrecord")[0], "val.tfrecord: record 0");
  const Label* sign = nullptr;
  for (const auto& l : f.laser_labels)
    if (l.id == "UU79um1kt-7bnbYP6ZXsFw") sign = &l;
  ASSERT_NE(sign, nullptr);
  EXPECT_EQ(sign->type, kSign);
  const auto xyz = kitti_xyz("1000000.bin");
  std::vector<int> inside;
  const GtBox box = gt_box(sign->box);
  for (int i = 0; i < 800; ++i)
    if (box_contains(box, Eigen::Vector3d(xyz[i * 3], xyz[i * 3 + 1], xyz[i * 3 + 2]))) inside.push_back(i);
  EXPECT_EQ(inside, (std::vector<int>{142, 143, 144, 145, 146, 147, 148, 149, 150}));

  // Close removal around the vehicle origin, the strict crop, cells and voxels (spec: Waymo §8).
  const BevGrid grid = waymo_grid();
  EXPECT_EQ(grid.size_x(), 256);
  EXPECT_EQ(grid.size_z(), 13);
  const struct {
    const char* file;
    int points, cells;
  } expected[] = {{"0000000.bin", 715, 193}, {"1000000.bin", 453, 269}};
  for (const auto& e : expected) {
    const auto all = kitti_xyz(e.file);
    std::vector<float> kept;
    for (int i = 0; i < 800; ++i) {
      const float x = all[i * 3], y = all[i * 3 + 1], z = all[i * 3 + 2];
      if (std::abs(x) < 1 && std::abs(y) < 1) continue;
      if (grid.contains(x, y, z)) kept.insert(kept.end(), {x, y, z});
    }
    EXPECT_EQ(kept.size() / 3, static_cast<std::size_t>(e.points)) << e.file;
    const auto cells = non_empty_cells(kept.data(), kept.size() / 3, grid);
    const auto voxels = voxelize(kept.data(), kept.size() / 3, grid);
    EXPECT_EQ(std::count(cells.begin(), cells.end(), 1), e.cells) << e.file;
    EXPECT_EQ(std::count(voxels.begin(), voxels.end(), 1), e.cells) << e.file;
  }
}

TEST(Waymo, TheWalkerSkipsUnknownFieldsAndTakesPackedOrUnpackedScalars) {
  WireWriter unknown;
  unknown.f32(99, 1.5f);
  unknown.varint(100, 7);
  unknown.bytes(101, "skip me");
  unknown.f64(102, 2.5);
  // Packed beam inclinations (wire type 2), then one more unpacked.
  std::vector<double> beams = {-0.2, -0.1, 0.0};
  WireWriter packed_cal;
  packed_cal.varint(1, kTop);
  packed_cal.bytes(2, std::string_view(reinterpret_cast<const char*>(beams.data()), beams.size() * 8));
  packed_cal.f64(2, 0.05);
  packed_cal.bytes(77, unknown.str());
  WireWriter context;
  context.message(3, packed_cal);
  WireWriter frame;
  frame.bytes(1000, "an extension");
  frame.message(1, context);
  frame.varint(2, static_cast<std::uint64_t>(std::int64_t(-5)));  // a negative int64: 10 bytes
  const Frame f = parse_frame(frame.str() + unknown.str(), "w");
  ASSERT_EQ(f.laser_calibrations.size(), 1u);
  EXPECT_EQ(f.laser_calibrations[0].beam_inclinations, (std::vector<double>{-0.2, -0.1, 0.0, 0.05}));
  EXPECT_EQ(f.timestamp_micros, -5);

  // Each malformed field is one line naming the message path and the field.
  WireWriter bad_ts;
  bad_ts.f64(2, 1.0);
  EXPECT_EQ(error_of([&] { parse_frame(bad_ts.str(), "seg.tfrecord: record 3"); }),
            "seg.tfrecord: record 3: Frame.timestamp_micros: wire type 1, expected 0");
  WireWriter short_pose;
  short_pose.message(3, [] {
    WireWriter t;
    t.unpacked(1, std::vector<double>(12, 0.0));
    return t;
  }());
  EXPECT_EQ(error_of([&] { parse_frame(short_pose.str(), "r"); }), "r: Frame.pose.transform: 12 values, expected 16");
  WireWriter bad_box;
  WireWriter label;
  WireWriter box;
  box.varint(5, 3);
  label.message(1, box);
  bad_box.message(6, WireWriter());
  bad_box.message(6, label);
  EXPECT_EQ(error_of([&] { parse_frame(bad_box.str(), "r"); }), "r: Frame.laser_labels[1].box.length: wire type 0, expected 1");
  std::string truncated = serialize_frame(f);
  truncated.resize(truncated.size() - 3);
  EXPECT_NE(error_of([&] { parse_frame(truncated, "r"); }).find("r: Frame"), std::string::npos);
  EXPECT_NE(error_of([&] { parse_frame(std::string("\x0f", 1), "r"); }).find("bad wire type 7"), std::string::npos);
  EXPECT_NE(error_of([&] { parse_frame(std::string(11, '\xff'), "r"); }).find("varint"), std::string::npos);
}

// ---- range images ----

struct Pixel {
  float range, intensity, elongation, nlz;
};

std::string range_image(int h, int w, const std::vector<Pixel>& px) {
  MatrixFloat m;
  m.dims = {h, w, 4};
  for (const auto& p : px) m.data.insert(m.data.end(), {p.range, p.intensity, p.elongation, p.nlz});
  return zlib_deflate(serialize_matrix_float(m));
}

Matrix4d transform(double yaw, double x, double y, double z) {
  Matrix4d m{};
  m[0] = std::cos(yaw), m[1] = -std::sin(yaw), m[4] = std::sin(yaw), m[5] = std::cos(yaw), m[10] = 1, m[15] = 1;
  m[3] = x, m[7] = y, m[11] = z;
  return m;
}

Eigen::Matrix4d eigen(const Matrix4d& m) {
  Eigen::Matrix4d e;
  for (int i = 0; i < 16; ++i) e(i / 4, i % 4) = m[i];
  return e;
}

struct Synthetic {
  Frame frame;
  std::vector<Eigen::Vector3d> expected;  // in order: TOP row-major, then FRONT
  std::vector<float> intensities;
};

// A frame with a TOP lidar (its own beams, pixel poses) and a FRONT lidar (uniform beams), listed FRONT
// first; the expected points computed here in double precision, straight from the spec's formulas.
Synthetic synthetic_frame(bool front_second_return = false) {
  Synthetic s;
  Frame& f = s.frame;
  f.has_pose = true;
  f.pose = transform(0.3, 1000.0, -2000.0, 10.0);
  LaserCalibration top;
  top.name = kTop;
  top.beam_inclinations = {-0.30, -0.22, -0.15, -0.09, -0.04, 0.0, 0.02, 0.04};
  top.has_extrinsic = true;
  top.extrinsic = transform(2.5914, 1.43, 0.0, 2.184);
  LaserCalibration front;
  front.name = kFront;
  front.beam_inclination_min = -M_PI / 2;
  front.beam_inclination_max = M_PI / 6;
  front.has_extrinsic = true;
  front.extrinsic = transform(-0.0226, 4.07, 0.0, 0.69);
  f.laser_calibrations = {front, top};

  std::mt19937 rng(5);
  std::uniform_real_distribution<float> range(2.0f, 70.0f), unit(0.0f, 1.0f);
  const auto make = [&](const LaserCalibration& cal, int h, int w, std::vector<std::array<double, 6>>* poses) {
    std::vector<Pixel> px;
    std::vector<double> inc(h);
    for (int k = 0; k < h; ++k)
      inc[k] = cal.beam_inclinations.empty()
                   ? cal.beam_inclination_min + (k + 0.5) / h * (cal.beam_inclination_max - cal.beam_inclination_min)
                   : cal.beam_inclinations[k];
    const Eigen::Matrix4d e = eigen(cal.extrinsic);
    const double az_corr = std::atan2(e(1, 0), e(0, 0));
    const Eigen::Matrix4d f_inv = eigen(f.pose).inverse();
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) {
        const float u = unit(rng);
        const float rg = u < 0.15f ? 0.0f : (u < 0.2f ? -1.0f : range(rng));
        const Pixel p{rg, unit(rng) * 100, unit(rng), unit(rng) < 0.1f ? 1.0f : -1.0f};
        px.push_back(p);
        std::array<double, 6> q{0.01 * r, -0.002 * c, 0.3 + 0.0005 * c, 1000.0 + 0.03 * c, -2000.0 - 0.01 * c, 10.0 + 0.001 * r};
        if (poses) poses->push_back(q);
        if (!(rg > 0)) continue;
        const double in = inc[h - 1 - r];
        const double az = M_PI * (1.0 - (2.0 * c + 1.0) / w) - az_corr;
        const Eigen::Vector4d ps(rg * std::cos(az) * std::cos(in), rg * std::sin(az) * std::cos(in), rg * std::sin(in), 1.0);
        Eigen::Vector3d pv = (e * ps).head<3>();
        if (poses) {
          const Eigen::Matrix3d rp = (Eigen::AngleAxisd(q[2], Eigen::Vector3d::UnitZ()) *
                                      Eigen::AngleAxisd(q[1], Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(q[0], Eigen::Vector3d::UnitX()))
                                         .toRotationMatrix();
          const Eigen::Vector3d g = rp * pv + Eigen::Vector3d(q[3], q[4], q[5]);
          pv = (f_inv * g.homogeneous()).head<3>();
        }
        s.expected.push_back(pv);
        s.intensities.push_back(p.intensity);
      }
    return px;
  };
  std::vector<std::array<double, 6>> poses;
  const auto top_px = make(top, 8, 32, &poses);
  const auto front_px = make(front, 4, 16, nullptr);
  Laser lt;
  lt.name = kTop;
  lt.ri_return1.range_image_compressed = range_image(8, 32, top_px);
  MatrixFloat pm;
  pm.dims = {8, 32, 6};
  for (const auto& q : poses)
    for (double v : q) pm.data.push_back(static_cast<float>(v));
  lt.ri_return1.range_image_pose_compressed = zlib_deflate(serialize_matrix_float(pm));
  Laser lf;
  lf.name = kFront;
  lf.ri_return1.range_image_compressed = range_image(4, 16, front_px);
  if (front_second_return) lf.ri_return2.range_image_compressed = range_image(4, 16, front_px);
  f.lasers = {lf, lt};
  return s;
}

TEST(Waymo, RangeImagesDecodeToTheSpecPointsInEveryLidar) {
  const Synthetic s = synthetic_frame();
  // Through the whole container: Frame -> record -> file bytes -> record -> Frame.
  const std::string file = join_tfrecords({serialize_frame(s.frame)});
  const Frame f = parse_frame(split_tfrecords(file, "synthetic")[0], "synthetic: record 0");
  const WaymoPoints p = frame_points(f, "synthetic: record 0");
  ASSERT_EQ(p.size(), s.expected.size());
  ASSERT_GT(p.size(), 200u);
  double worst = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector3d got(p.xyz[i * 3], p.xyz[i * 3 + 1], p.xyz[i * 3 + 2]);
    worst = std::max(worst, (got - s.expected[i]).norm());
    EXPECT_FLOAT_EQ(p.intensity[i], s.intensities[i]);
  }
  // float32 arithmetic on global coordinates of about 2 km: a few float32 ulps there (0.24 mm).
  EXPECT_LT(worst, 3e-3);
  EXPECT_EQ(p.laser.front(), kTop);
  EXPECT_EQ(p.laser.back(), kFront);

  // The second return only when asked for.
  const Synthetic two = synthetic_frame(true);
  const std::size_t first_only = frame_points(two.frame, "s").size();
  RangeImageOptions both;
  both.second_return = true;
  const auto front = static_cast<std::size_t>(std::count(p.laser.begin(), p.laser.end(), kFront));
  EXPECT_GT(front, 0u);
  EXPECT_EQ(frame_points(two.frame, "s", both).size(), first_only + front);
}

TEST(Waymo, AMalformedRangeImageIsOneErrorNamingTheLidarAndField) {
  const auto with = [](auto&& edit) {
    Synthetic s = synthetic_frame();
    edit(s.frame);
    return error_of([&] { frame_points(s.frame, "seg.tfrecord: record 2"); });
  };
  EXPECT_EQ(with([](Frame& f) { f.lasers[1].ri_return1.range_image_compressed = "not zlib"; }),
            "seg.tfrecord: record 2: laser TOP: ri_return1.range_image_compressed: does not inflate (zlib: incorrect header check)");
  EXPECT_NE(with([](Frame& f) {
              auto& c = f.lasers[1].ri_return1.range_image_compressed;
              c = zlib_inflate(c, "");
              c = zlib_deflate(c).substr(0, 100);
            }).find("laser TOP: ri_return1.range_image_compressed: does not inflate"),
            std::string::npos);
  EXPECT_EQ(with([](Frame& f) {
              MatrixFloat m;
              m.dims = {8, 32, 3};
              m.data.assign(8 * 32 * 3, 1.0f);
              f.lasers[1].ri_return1.range_image_compressed = zlib_deflate(serialize_matrix_float(m));
            }),
            "seg.tfrecord: record 2: laser TOP: ri_return1.range_image_compressed: shape [8, 32, 3], expected [H, W, 4]");
  EXPECT_EQ(with([](Frame& f) {
              MatrixFloat m;
              m.dims = {8, 32, 4};
              m.data.assign(100, 1.0f);
              f.lasers[1].ri_return1.range_image_compressed = zlib_deflate(serialize_matrix_float(m));
            }),
            "seg.tfrecord: record 2: laser TOP: ri_return1.range_image_compressed: MatrixFloat: shape [8, 32, 4] holds 1024 values, data has 100");
  EXPECT_EQ(with([](Frame& f) { f.laser_calibrations[1].beam_inclinations.pop_back(); }),
            "seg.tfrecord: record 2: laser TOP: LaserCalibration.beam_inclinations: 7 values for an image of 8 rows");
  EXPECT_EQ(with([](Frame& f) { f.lasers[1].ri_return1.range_image_pose_compressed.clear(); }),
            "seg.tfrecord: record 2: laser TOP: ri_return1.range_image_pose_compressed: missing (TOP needs its pixel poses)");
  EXPECT_EQ(with([](Frame& f) { f.laser_calibrations.pop_back(); }),
            "seg.tfrecord: record 2: laser TOP: Frame.context.laser_calibrations: no calibration for this lidar");
  EXPECT_EQ(with([](Frame& f) { f.has_pose = false; }),
            "seg.tfrecord: record 2: Frame.pose: missing (needed for the TOP lidar's pixel poses)");
  // A zlib bomb stops at the limit.
  EXPECT_NE(error_of([] { zlib_inflate(zlib_deflate(std::string(1 << 20, '\0')), "b", 1000); }).find("b: inflates past 1000 bytes"),
            std::string::npos);
}

}  // namespace
}  // namespace motionlab::data::waymo

// ---- the synthetic world in Waymo's format ----

namespace motionlab::data::waymo {
namespace {

TEST(WaymoSynth, DecodedPointsLieOnTheWorldAndInsideTheirLabels) {
  using namespace synth;
  SynthOptions opt;
  opt.profile = "tiny";
  const SynthProfile& prof = synth_profiles().get("tiny");
  SceneOptions so = prof.scene;
  so.duration_s = prof.duration_s;
  const World world(scene_seed(opt.seed, 0), so);
  const WaymoLidarSpec lidar;
  const int i = 12;
  std::uint64_t pixels = 0;
  const Frame written = waymo_frame(world, opt, prof, 0, i, lidar, &pixels);
  const Frame f = parse_frame(split_tfrecords(join_tfrecords({serialize_frame(written)}), "s")[0], "s: record 0");
  const WaymoPoints p = frame_points(f, "s: record 0");
  ASSERT_EQ(p.size(), pixels);
  ASSERT_GT(p.size(), 40000u);

  // Each decoded point, taken back to the global frame, is where the world's first hit along its ray is
  // (within the lidar's range noise, 1.2 cm sigma): the range image, inclinations, azimuths, extrinsic and
  // pixel poses agree with the caster.
  const EgoPose ego = world.ego_pose(i * 0.1);
  const SensorPose sensor = lidar.sensor(ego);
  const Caster caster(world, i * 0.1, sensor, lidar.caster_spec(prof.lidar));
  std::size_t checked = 0, off = 0;
  for (std::size_t k = 0; k < p.size(); k += 13) {
    const Eigen::Vector3d g = ego.rotation * Eigen::Vector3d(p.xyz[k * 3], p.xyz[k * 3 + 1], p.xyz[k * 3 + 2]) + ego.translation;
    const Eigen::Vector3d d = g - sensor.t;
    const Hit hit = caster.cast(d.normalized());
    ++checked;
    if (!(hit.range > 0) || std::abs(hit.range - d.norm()) > 0.08) ++off;
  }
  EXPECT_GT(checked, 3000u);
  EXPECT_LT(double(off) / double(checked), 0.005) << off << " of " << checked;

  // The labels are in the vehicle frame: an agent's points fall inside its box.
  std::size_t labelled = 0;
  for (const auto& l : f.laser_labels) {
    if (l.num_lidar_points_in_box < 30) continue;
    const GtBox box = gt_box(l.box);
    int inside = 0;
    for (std::size_t k = 0; k < p.size(); ++k)
      inside += box_contains(box, Eigen::Vector3d(p.xyz[k * 3], p.xyz[k * 3 + 1], p.xyz[k * 3 + 2])) ? 1 : 0;
    EXPECT_GE(inside, 0.9 * l.num_lidar_points_in_box) << l.id;
    EXPECT_LE(inside, 1.3 * l.num_lidar_points_in_box + 5) << l.id;
    ++labelled;
  }
  EXPECT_GE(labelled, 3u);
}

}  // namespace
}  // namespace motionlab::data::waymo

// ---- the folder of a real Waymo download ----

namespace motionlab::data::waymo {
namespace {

TEST(WaymoFolder, TrainingIsTrainValidationIsTestAndValNeedsASplitFile) {
  test::TempDir d;
  const std::string seg = read_file(fixture("waymo_format/validation/val.tfrecord"));
  std::filesystem::create_directories(d.path() / "training");
  std::filesystem::create_directories(d.path() / "validation");
  d.write("training/segment-b_with_camera_labels.tfrecord", seg);
  d.write("training/segment-a_with_camera_labels.tfrecord", seg);
  d.write("validation/segment-c_with_camera_labels.tfrecord", seg);
  d.write("training/notes.txt", "not a segment");
  const auto files = segment_files(d.path());
  ASSERT_EQ(files.size(), 3u);
  EXPECT_EQ(files[0].filename(), "segment-a_with_camera_labels.tfrecord");
  EXPECT_EQ(files[2].parent_path().filename(), "validation");
  const Splits s = waymo_splits(d.path());
  EXPECT_EQ(s.scenes.at("train"), (std::vector<int>{0, 1}));
  EXPECT_EQ(s.scenes.at("test"), (std::vector<int>{2}));
  EXPECT_EQ(s.scenes.count("val"), 0u);
  // The fingerprint names each segment and its size; a folder that is not there has none.
  const auto fp = waymo_fingerprint(d.path());
  EXPECT_EQ(fp["segments"].size(), 3u);
  EXPECT_EQ(waymo_fingerprint(d.path() / "none")["segments"].size(), 0u);
  // A val split needs splits.txt; a one-frame segment yields no samples.
  PrepareOptions o;
  o.dataset = d.path();
  o.out = d.path() / "cache";
  o.data.format = "waymo";
  o.progress = false;
  o.splits = {"val"};
  EXPECT_NE(error_of([&] { prepare_waymo_cache(o); }).find("no 'val' split (training/ is train, validation/ test; add splits.txt"),
            std::string::npos);
  o.splits = {"test"};
  EXPECT_NE(error_of([&] { prepare_waymo_cache(o); }).find("split 'test' yields no samples"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(o.out)) << "a refused prepare writes nothing";
  EXPECT_EQ(sample_frames(199), (std::vector<int>{10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120, 130, 140, 150, 160, 170, 180}));
  EXPECT_EQ(sample_frames(20), std::vector<int>{});
  EXPECT_EQ(sample_frames(21), std::vector<int>{10});
  EXPECT_NE(error_of([&] { segment_files(d.path() / "training/notes.txt"); }).find("no such dataset folder"), std::string::npos);
  std::filesystem::create_directories(d.path() / "empty");
  EXPECT_NE(error_of([&] { segment_files(d.path() / "empty"); }).find("no Waymo segments"), std::string::npos);
}

}  // namespace
}  // namespace motionlab::data::waymo
