// Point labels: lidarseg files (uint8 class index per point of a keyframe, in file order), the FG/BG split
// of the paper (the 23 "thing" classes are FG, by name, with indices read from category.json), close
// (ego) point removal, and seeded partial annotation.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace motionlab::data {

// Internal label codes of the reference: 1 = BG, 2 = FG, 3 = unannotated.
constexpr std::uint8_t kBg = 1, kFg = 2, kUnannotated = 3;

// The 23 foreground class names of nuScenes-lidarseg (spec section 4).
const std::vector<std::string>& foreground_class_names();

// Lookup from lidarseg class index to kFg / kBg, built from (name, index) pairs of category.json.
// InputError if a category has no index (a release without lidarseg) or two share one.
std::array<std::uint8_t, 256> fgbg_lookup(const std::vector<std::pair<std::string, int>>& categories,
                                          const std::string& source);

// Reads a lidarseg .bin; InputError naming the file when its size is not `expected_points` bytes.
std::vector<std::uint8_t> read_lidarseg(const std::filesystem::path& path, std::size_t expected_points);

// Close points, |x| < 1 and |y| < 1 (a 2 m square around the sensor: the ego vehicle's returns).
bool is_close_point(float x, float y, double half_size = 1.0);

// Seeded partial annotation: the first floor(ratio * n) entries of a permutation of the n points, seeded
// from the sample_data token and a global seed (the reference draws it unseeded). 1 = annotated.
// The whole permutation as ranks: point p is annotated at ratio r iff rank[p] < annotated_count(n, r), which
// equals annotation_mask(n, r, token, seed)[p] for every r (one cache serves every ratio).
std::vector<std::uint32_t> annotation_ranks(std::size_t n, const std::string& token, std::uint64_t seed);
std::size_t annotated_count(std::size_t n, double ratio);
std::vector<std::uint8_t> annotation_mask(std::size_t n, double ratio, const std::string& token, std::uint64_t seed);

}  // namespace motionlab::data
