#include "data/labels.hpp"

#include <algorithm>
#include <cmath>
#include <map>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/sha256.hpp"

namespace motionlab::data {

const std::vector<std::string>& foreground_class_names() {
  static const std::vector<std::string> names = {
      "animal",
      "human.pedestrian.adult",
      "human.pedestrian.child",
      "human.pedestrian.construction_worker",
      "human.pedestrian.personal_mobility",
      "human.pedestrian.police_officer",
      "human.pedestrian.stroller",
      "human.pedestrian.wheelchair",
      "movable_object.barrier",
      "movable_object.debris",
      "movable_object.pushable_pullable",
      "movable_object.trafficcone",
      "static_object.bicycle_rack",
      "vehicle.bicycle",
      "vehicle.bus.bendy",
      "vehicle.bus.rigid",
      "vehicle.car",
      "vehicle.construction",
      "vehicle.emergency.ambulance",
      "vehicle.emergency.police",
      "vehicle.motorcycle",
      "vehicle.trailer",
      "vehicle.truck"};
  return names;
}

std::array<std::uint8_t, 256> fgbg_lookup(const std::vector<std::pair<std::string, int>>& categories,
                                          const std::string& source) {
  std::array<std::uint8_t, 256> lut;
  lut.fill(0);  // 0 = an index no category has
  const auto& fg = foreground_class_names();
  std::map<int, std::string> seen;
  for (const auto& [name, index] : categories) {
    if (index < 0 || index > 255)
      throw InputError(source + ": category '" + name + "' has no lidarseg index (a release without lidarseg?)");
    if (!seen.emplace(index, name).second)
      throw InputError(source + ": categories '" + seen[index] + "' and '" + name + "' share index " +
                       std::to_string(index));
    lut[std::size_t(index)] = std::find(fg.begin(), fg.end(), name) != fg.end() ? kFg : kBg;
  }
  return lut;
}

std::vector<std::uint8_t> read_lidarseg(const std::filesystem::path& path, std::size_t expected_points) {
  const std::string bytes = read_file(path);
  if (bytes.size() != expected_points)
    throw InputError(path.string() + ": " + std::to_string(bytes.size()) + " labels for " +
                     std::to_string(expected_points) + " points (one uint8 per point of the keyframe)");
  return std::vector<std::uint8_t>(bytes.begin(), bytes.end());
}

bool is_close_point(float x, float y, double half_size) {
  return std::abs(double(x)) < half_size && std::abs(double(y)) < half_size;
}

namespace {
// SplitMix64: a small, fully specified generator, so masks are the same on every platform and library.
struct SplitMix64 {
  std::uint64_t s;
  std::uint64_t next() {
    std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }
  // Uniform in [0, bound) without modulo bias (rejection).
  std::uint64_t below(std::uint64_t bound) {
    const std::uint64_t limit = UINT64_MAX - UINT64_MAX % bound;
    std::uint64_t v;
    do v = next(); while (v >= limit);
    return v % bound;
  }
};
}  // namespace

namespace {
// The permutation of one keyframe's points: a Fisher-Yates shuffle seeded from the token and the global
// seed, run for its first `k` steps (perm[0..k) is then a uniform k-subset in order of drawing).
std::vector<std::uint32_t> seeded_permutation(std::size_t n, std::size_t k, const std::string& token, std::uint64_t seed) {
  Sha256 h;
  h.update(token);
  h.update(&seed, sizeof seed);
  const auto d = h.digest();
  std::uint64_t s = 0;
  for (int i = 0; i < 8; ++i) s = (s << 8) | d[std::size_t(i)];
  SplitMix64 rng{s};
  std::vector<std::uint32_t> perm(n);
  for (std::size_t i = 0; i < n; ++i) perm[i] = std::uint32_t(i);
  for (std::size_t i = 0; i < k && i + 1 < n; ++i) {
    const std::size_t j = i + std::size_t(rng.below(n - i));
    std::swap(perm[i], perm[j]);
  }
  return perm;
}
}  // namespace

std::vector<std::uint32_t> annotation_ranks(std::size_t n, const std::string& token, std::uint64_t seed) {
  const auto perm = seeded_permutation(n, n, token, seed);
  std::vector<std::uint32_t> rank(n);
  for (std::size_t i = 0; i < n; ++i) rank[perm[i]] = std::uint32_t(i);
  return rank;
}

std::size_t annotated_count(std::size_t n, double ratio) {
  return std::min(n, std::size_t(std::floor(ratio * double(n))));
}

std::vector<std::uint8_t> annotation_mask(std::size_t n, double ratio, const std::string& token, std::uint64_t seed) {
  std::vector<std::uint8_t> mask(n, 0);
  const std::size_t k = annotated_count(n, ratio);
  if (k == 0) return mask;
  if (k >= n) {
    std::fill(mask.begin(), mask.end(), 1);
    return mask;
  }
  const auto perm = seeded_permutation(n, k, token, seed);
  for (std::size_t i = 0; i < k; ++i) mask[perm[i]] = 1;
  return mask;
}

}  // namespace motionlab::data
