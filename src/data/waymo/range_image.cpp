#include "data/waymo/range_image.hpp"

#include <algorithm>
#include <array>
#include <cmath>

#include <fmt/format.h>
#include <zlib.h>

#include "core/error.hpp"
#include "data/waymo/wire.hpp"

namespace motionlab::data::waymo {
namespace {

constexpr const char* kMatrixNames[] = {nullptr, "data", "shape"};
constexpr const char* kShapeNames[] = {nullptr, "dims"};

using Mat3f = std::array<float, 9>;

// Rz(yaw) * Ry(pitch) * Rx(roll), right-handed.
Mat3f rotation_rpy(float roll, float pitch, float yaw) {
  const float cr = std::cos(roll), sr = std::sin(roll), cp = std::cos(pitch), sp = std::sin(pitch),
              cy = std::cos(yaw), sy = std::sin(yaw);
  return {cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,
          sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
          -sp,     cp * sr,                cp * cr};
}

struct Image {
  int h = 0, w = 0, c = 0;
  std::vector<float> v;
};

Image decode_image(const std::string& compressed, int channels, const std::string& where, std::size_t max_bytes) {
  const auto m = parse_matrix_float(zlib_inflate(compressed, where, max_bytes), where);
  if (m.dims.size() != 3 || m.dims[0] <= 0 || m.dims[1] <= 0 || m.dims[2] != channels)
    throw InputError(fmt::format("{}: shape [{}], expected [H, W, {}]", where, fmt::join(m.dims, ", "), channels));
  return {m.dims[0], m.dims[1], m.dims[2], m.data};
}

}  // namespace

std::string zlib_inflate(std::string_view compressed, const std::string& where, std::size_t max_bytes) {
  z_stream s{};
  if (inflateInit(&s) != Z_OK) throw RuntimeFailure(where + ": zlib inflateInit failed");
  s.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(compressed.data()));
  s.avail_in = static_cast<uInt>(compressed.size());
  std::string out;
  std::size_t chunk = std::max<std::size_t>(compressed.size() * 4, 1 << 16);
  int rc = Z_OK;
  while (rc != Z_STREAM_END) {
    if (out.size() >= max_bytes) {
      inflateEnd(&s);
      throw InputError(fmt::format("{}: inflates past {} bytes", where, max_bytes));
    }
    const std::size_t at = out.size();
    out.resize(std::min(at + chunk, max_bytes));
    s.next_out = reinterpret_cast<Bytef*>(out.data() + at);
    s.avail_out = static_cast<uInt>(out.size() - at);
    rc = inflate(&s, Z_NO_FLUSH);
    out.resize(out.size() - s.avail_out);
    if (rc == Z_BUF_ERROR && s.avail_in == 0) rc = Z_DATA_ERROR;  // input ended before the stream did
    if (rc != Z_OK && rc != Z_STREAM_END) {
      const std::string msg = s.msg ? s.msg : "truncated stream";
      inflateEnd(&s);
      throw InputError(fmt::format("{}: does not inflate (zlib: {})", where, msg));
    }
    chunk *= 2;
  }
  inflateEnd(&s);
  return out;
}

std::string zlib_deflate(std::string_view bytes, int level) {
  uLongf n = compressBound(static_cast<uLong>(bytes.size()));
  std::string out(n, '\0');
  if (compress2(reinterpret_cast<Bytef*>(out.data()), &n, reinterpret_cast<const Bytef*>(bytes.data()),
                static_cast<uLong>(bytes.size()), level) != Z_OK)
    throw RuntimeFailure("zlib compress2 failed");
  out.resize(n);
  return out;
}

MatrixFloat parse_matrix_float(std::string_view bytes, const std::string& where) {
  WireReader r(bytes, where, "MatrixFloat");
  r.names(kMatrixNames, 3);
  MatrixFloat m;
  while (r.next()) {
    if (r.field() == 1) {
      r.append(m.data);
    } else if (r.field() == 2) {
      auto s = r.message("shape");
      s.names(kShapeNames, 2);
      while (s.next()) {
        if (s.field() == 1) s.append(m.dims);
        else s.skip();
      }
    } else {
      r.skip();
    }
  }
  std::int64_t n = m.dims.empty() ? 0 : 1;
  for (const auto d : m.dims) {
    if (d < 0) throw InputError(fmt::format("{}: MatrixFloat.shape: negative dimension {}", where, d));
    n *= d;
    if (n > (std::int64_t(1) << 32)) throw InputError(fmt::format("{}: MatrixFloat.shape: too large", where));
  }
  if (n != static_cast<std::int64_t>(m.data.size()))
    throw InputError(fmt::format("{}: MatrixFloat: shape [{}] holds {} values, data has {}", where,
                                 fmt::join(m.dims, ", "), n, m.data.size()));
  return m;
}

std::string serialize_matrix_float(const MatrixFloat& m) {
  WireWriter shape;
  shape.packed(1, m.dims);
  WireWriter w;
  w.packed(1, m.data);
  w.message(2, shape);
  return w.str();
}

std::vector<float> row_inclinations(const LaserCalibration& c, int height) {
  std::vector<float> inc(static_cast<std::size_t>(height));
  if (!c.beam_inclinations.empty()) {
    for (int k = 0; k < height; ++k) inc[k] = static_cast<float>(c.beam_inclinations[k]);
  } else {
    const auto lo = static_cast<float>(c.beam_inclination_min), hi = static_cast<float>(c.beam_inclination_max);
    for (int k = 0; k < height; ++k) inc[k] = lo + (static_cast<float>(k) + 0.5f) / static_cast<float>(height) * (hi - lo);
  }
  std::reverse(inc.begin(), inc.end());
  return inc;
}

WaymoPoints frame_points(const Frame& frame, const std::string& where, const RangeImageOptions& options) {
  WaymoPoints out;
  std::vector<const Laser*> lasers;
  for (const auto& l : frame.lasers)
    if (!l.ri_return1.empty() || !l.ri_return2.empty()) lasers.push_back(&l);
  std::stable_sort(lasers.begin(), lasers.end(), [](const Laser* a, const Laser* b) { return a->name < b->name; });
  if (lasers.empty()) return out;
  if (!frame.has_pose) throw InputError(fmt::format("{}: Frame.pose: missing (needed for the TOP lidar's pixel poses)", where));

  // F^-1 in float32 (rigid: [R^T, -R^T t]).
  Mat3f fr{};
  std::array<float, 3> ft{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) fr[i * 3 + j] = static_cast<float>(frame.pose[j * 4 + i]);
  }
  for (int i = 0; i < 3; ++i)
    ft[i] = -(fr[i * 3] * static_cast<float>(frame.pose[3]) + fr[i * 3 + 1] * static_cast<float>(frame.pose[7]) +
              fr[i * 3 + 2] * static_cast<float>(frame.pose[11]));

  for (const Laser* laser : lasers) {
    const std::string lw = fmt::format("{}: laser {}", where, laser_name(laser->name));
    const LaserCalibration* cal = frame.calibration(laser->name);
    if (cal == nullptr) throw InputError(lw + ": Frame.context.laser_calibrations: no calibration for this lidar");
    if (!cal->has_extrinsic) throw InputError(lw + ": LaserCalibration.extrinsic: missing");
    std::array<float, 16> e{};
    for (int i = 0; i < 16; ++i) e[i] = static_cast<float>(cal->extrinsic[i]);
    const float az_corr = std::atan2(e[4], e[0]);

    Image pose;
    if (laser->name == kTop) {
      if (laser->ri_return1.range_image_pose_compressed.empty())
        throw InputError(lw + ": ri_return1.range_image_pose_compressed: missing (TOP needs its pixel poses)");
      pose = decode_image(laser->ri_return1.range_image_pose_compressed, 6, lw + ": ri_return1.range_image_pose_compressed",
                          options.max_image_bytes);
    }

    for (int ret = 0; ret < (options.second_return ? 2 : 1); ++ret) {
      const RangeImage& ri = ret == 0 ? laser->ri_return1 : laser->ri_return2;
      if (ri.empty()) continue;
      const std::string iw = fmt::format("{}: ri_return{}.range_image_compressed", lw, ret + 1);
      const Image img = decode_image(ri.range_image_compressed, 4, iw, options.max_image_bytes);
      if (!cal->beam_inclinations.empty() && cal->beam_inclinations.size() != static_cast<std::size_t>(img.h))
        throw InputError(fmt::format("{}: LaserCalibration.beam_inclinations: {} values for an image of {} rows", lw,
                                     cal->beam_inclinations.size(), img.h));
      if (laser->name == kTop && (pose.h != img.h || pose.w != img.w))
        throw InputError(fmt::format("{}: ri_return1.range_image_pose_compressed: shape [{}, {}, 6], the range image is [{}, {}, 4]",
                                     lw, pose.h, pose.w, img.h, img.w));
      const std::vector<float> inc = row_inclinations(*cal, img.h);
      std::vector<float> caz(img.w), saz(img.w);
      constexpr float kPi = 3.14159265358979323846f;
      for (int c = 0; c < img.w; ++c) {
        const float az = kPi * (1.0f - static_cast<float>(2 * c + 1) / static_cast<float>(img.w)) - az_corr;
        caz[c] = std::cos(az);
        saz[c] = std::sin(az);
      }
      for (int r = 0; r < img.h; ++r) {
        const float ci = std::cos(inc[r]), si = std::sin(inc[r]);
        for (int c = 0; c < img.w; ++c) {
          const float* px = &img.v[(static_cast<std::size_t>(r) * img.w + c) * 4];
          const float range = px[0];
          if (!(range > 0.0f)) continue;
          const float sx = range * caz[c] * ci, sy = range * saz[c] * ci, sz = range * si;
          float p[3];
          for (int i = 0; i < 3; ++i) p[i] = e[i * 4] * sx + e[i * 4 + 1] * sy + e[i * 4 + 2] * sz + e[i * 4 + 3];
          if (laser->name == kTop) {
            const float* q = &pose.v[(static_cast<std::size_t>(r) * pose.w + c) * 6];
            const Mat3f rp = rotation_rpy(q[0], q[1], q[2]);
            float g[3];
            for (int i = 0; i < 3; ++i) g[i] = rp[i * 3] * p[0] + rp[i * 3 + 1] * p[1] + rp[i * 3 + 2] * p[2] + q[3 + i];
            for (int i = 0; i < 3; ++i) p[i] = fr[i * 3] * g[0] + fr[i * 3 + 1] * g[1] + fr[i * 3 + 2] * g[2] + ft[i];
          }
          out.xyz.insert(out.xyz.end(), {p[0], p[1], p[2]});
          out.intensity.push_back(px[1]);
          out.elongation.push_back(px[2]);
          out.nlz.push_back(px[3]);
          out.laser.push_back(static_cast<std::uint8_t>(laser->name));
        }
      }
    }
  }
  return out;
}

}  // namespace motionlab::data::waymo
