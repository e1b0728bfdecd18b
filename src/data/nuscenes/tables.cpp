#include "data/nuscenes/tables.hpp"

#include <unistd.h>

#include <simdjson.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <fstream>
#include <functional>
#include <unordered_set>

#include "core/error.hpp"
#include "core/fs.hpp"

namespace fs = std::filesystem;
namespace od = simdjson::ondemand;

namespace motionlab::data::nuscenes {

namespace {

// Streams the rows of one table (a JSON array of objects), calling `row(object, index)` for each. The file
// is read in blocks and each record is parsed on its own, so memory stays at one block plus the records
// kept, whatever the table's size (sample_data.json of trainval is hundreds of MB).
void for_each_row(const fs::path& file, const std::function<void(od::object&, std::size_t)>& row) {
  if (!fs::exists(file)) throw InputError(file.string() + ": missing table");
  // A regular file of at most 8 GiB (the largest nuScenes table, sample_data.json of trainval, is about
  // 0.5 GB); a FIFO or a device is refused before the stream opens it.
  ::close(open_regular_file(file, std::uint64_t(8) << 30).fd);
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot read the table");
  // Blocks of 4 MB, or the file's size for a small table (ten small tables no longer zero 40 MB).
  std::error_code ec;
  const std::size_t kBlock = std::min<std::size_t>(std::size_t(1) << 22, std::max<std::uintmax_t>(fs::file_size(file, ec), 1) + 1);
  std::vector<char> block(kBlock);
  std::string record;  // the current object's bytes
  od::parser parser;
  std::size_t index = 0;
  int depth = 0;
  bool in_string = false, escape = false, started = false, closed = false;
  auto fail = [&](const std::string& what) {
    throw InputError(file.string() + ": malformed JSON near row " + std::to_string(index) + ": " + what);
  };
  while (in) {
    in.read(block.data(), std::streamsize(kBlock));
    const std::size_t n = std::size_t(in.gcount());
    for (std::size_t k = 0; k < n; ++k) {
      const char c = block[k];
      if (depth >= 1) record.push_back(c);
      if (in_string) {
        if (escape) escape = false;
        else if (c == '\\') escape = true;
        else if (c == '"') in_string = false;
        continue;
      }
      if (c == '"') {
        if (depth < 1) fail("expected a JSON array of records");
        in_string = true;
      } else if (c == '[' || c == '{') {
        if (!started) {
          if (c != '[') fail("expected a JSON array of records");
          started = true;
          continue;
        }
        if (closed) fail("data after the end of the array");
        if (depth == 0) {
          if (c != '{') fail("row " + std::to_string(index) + " is not an object");
          record.assign(1, '{');
        }
        ++depth;
      } else if (c == ']' || c == '}') {
        if (depth == 0) {
          if (c != ']' || !started || closed) fail("unbalanced brackets");
          closed = true;
          continue;
        }
        if (--depth == 0) {
          simdjson::padded_string padded(record);
          try {
            od::document doc = parser.iterate(padded);
            od::object obj;
            if (doc.get_object().get(obj)) fail("row " + std::to_string(index) + " is not an object");
            row(obj, index);
          } catch (const simdjson::simdjson_error& e) {
            fail(e.what());
          }
          ++index;
        }
      } else if (depth == 0 && !(c == ',' || c == ' ' || c == '\n' || c == '\r' || c == '\t')) {
        fail(started ? "expected an object" : "expected a JSON array of records");
      }
    }
  }
  if (!started || !closed || depth != 0) fail("the array is not closed (truncated file?)");
}

struct Row {
  const fs::path& file;
  std::size_t index;
  [[noreturn]] void bad(std::string_view field, const std::string& what) const {
    throw InputError(file.string() + ": row " + std::to_string(index) + ": field '" + std::string(field) + "' " + what);
  }
  std::string str(od::value v, std::string_view field) const {
    std::string_view s;
    if (v.get_string().get(s)) bad(field, "must be a string");
    return std::string(s);
  }
  std::int64_t integer(od::value v, std::string_view field) const {
    // Timestamps are integers in nuScenes, floats in Lyft's tables.
    double d;
    if (v.get_double().get(d)) bad(field, "must be a number");
    return std::int64_t(d);
  }
  double number(od::value v, std::string_view field) const {
    double d;
    if (v.get_double().get(d)) bad(field, "must be a number");
    return d;
  }
  template <std::size_t N>
  std::array<double, N> numbers(od::value v, std::string_view field) const {
    od::array a;
    if (v.get_array().get(a)) bad(field, "must be a list of " + std::to_string(N) + " numbers");
    std::array<double, N> out{};
    std::size_t k = 0;
    for (auto x : a) {
      double d;
      if (k >= N || x.get_double().get(d)) bad(field, "must be a list of " + std::to_string(N) + " numbers");
      out[k++] = d;
    }
    if (k != N) bad(field, "must be a list of " + std::to_string(N) + " numbers");
    return out;
  }
};

// One column of a table: its name, how to store it, whether every row must have it.
template <class T>
struct Field {
  const char* name;
  std::function<void(T&, od::value, const Row&, std::string_view)> set;
  bool required = true;
};

// Reads every row of `file` into a T through its fields (unknown keys are ignored, missing required ones
// are errors naming the row and field) and hands each to `keep`.
template <class T>
void read_table(const fs::path& file, const std::vector<Field<T>>& fields, const std::function<void(T&&)>& keep) {
  for_each_row(file, [&](od::object& o, std::size_t i) {
    const Row r{file, i};
    T rec{};
    std::uint64_t seen = 0;
    for (auto field : o) {
      const std::string_view k = field.unescaped_key();
      for (std::size_t j = 0; j < fields.size(); ++j)
        if (k == fields[j].name) {
          fields[j].set(rec, field.value(), r, k);
          seen |= std::uint64_t(1) << j;
          break;
        }
    }
    for (std::size_t j = 0; j < fields.size(); ++j)
      if (fields[j].required && !((seen >> j) & 1)) r.bad(fields[j].name, "is missing");
    keep(std::move(rec));
  });
}

template <class T>
auto text(std::string T::*m) {
  return [m](T& rec, od::value v, const Row& r, std::string_view k) { rec.*m = r.str(v, k); };
}
template <class T, class I>
auto integer(I T::*m) {
  return [m](T& rec, od::value v, const Row& r, std::string_view k) { rec.*m = I(r.integer(v, k)); };
}
template <class T>
auto vec3(Vec3 T::*m) {
  return [m](T& rec, od::value v, const Row& r, std::string_view k) { rec.*m = r.numbers<3>(v, k); };
}
template <class T>
auto quat(Quat T::*m) {
  return [m](T& rec, od::value v, const Row& r, std::string_view k) { rec.*m = r.numbers<4>(v, k); };
}
template <class T>
auto boolean(bool T::*m) {
  return [m](T& rec, od::value v, const Row& r, std::string_view k) {
    bool b;
    if (v.get_bool().get(b)) r.bad(k, "must be true or false");
    rec.*m = b;
  };
}

template <class T>
std::unordered_map<std::string, int> index_tokens(const std::vector<T>& rows, const fs::path& file) {
  std::unordered_map<std::string, int> idx;
  idx.reserve(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i)
    if (!idx.emplace(rows[i].token, int(i)).second)
      throw InputError(file.string() + ": duplicate token " + rows[i].token);
  return idx;
}

int resolve(const std::unordered_map<std::string, int>& idx, const std::string& token, const fs::path& file,
            const std::string& row_token, const char* field) {
  auto it = idx.find(token);
  if (it == idx.end())
    throw InputError(file.string() + ": row " + row_token + ": " + field + " '" + token + "' does not resolve");
  return it->second;
}

}  // namespace

const std::string& Tables::category_name(const Annotation& a) const {
  return categories[std::size_t(instances[std::size_t(a.instance)].category)].name;
}

Tables load_tables(const fs::path& root, const std::string& version) {
  Tables t;
  t.root = root;
  t.version = version;
  const fs::path dir = root / version;
  if (!fs::is_directory(dir)) throw InputError(dir.string() + ": no such table folder (dataroot/version)");
  auto table = [&](const char* name) { return dir / (std::string(name) + ".json"); };

  // sensor + calibrated_sensor first: sample_data rows are filtered to LIDAR_TOP through them.
  struct SensorRow {
    std::string token, channel;
  };
  std::unordered_map<std::string, std::string> channel_of_sensor;
  read_table<SensorRow>(table("sensor"), {{"token", text(&SensorRow::token)}, {"channel", text(&SensorRow::channel)}},
                        [&](SensorRow&& r) { channel_of_sensor[r.token] = r.channel; });
  struct CalibrationRow {
    Pose pose;
    std::string sensor;
  };
  std::unordered_set<std::string> lidar_top_calibrations;
  const fs::path cal_file = table("calibrated_sensor");
  read_table<CalibrationRow>(cal_file,
                             {{"token", [](CalibrationRow& c, od::value v, const Row& r, std::string_view k) {
                                 c.pose.token = r.str(v, k);
                               }},
                              {"sensor_token", text(&CalibrationRow::sensor)},
                              {"translation", [](CalibrationRow& c, od::value v, const Row& r, std::string_view k) {
                                 c.pose.translation = r.numbers<3>(v, k);
                               }},
                              {"rotation", [](CalibrationRow& c, od::value v, const Row& r, std::string_view k) {
                                 c.pose.rotation = r.numbers<4>(v, k);
                               }}},
                             [&](CalibrationRow&& c) {
                               auto it = channel_of_sensor.find(c.sensor);
                               if (it == channel_of_sensor.end())
                                 throw InputError(cal_file.string() + ": row " + c.pose.token + ": sensor_token '" +
                                                  c.sensor + "' does not resolve");
                               if (it->second != "LIDAR_TOP") return;
                               lidar_top_calibrations.insert(c.pose.token);
                               t.calibrations.push_back(std::move(c.pose));
                             });
  read_table<Pose>(table("ego_pose"),
                   {{"token", text(&Pose::token)}, {"translation", vec3(&Pose::translation)},
                    {"rotation", quat(&Pose::rotation)}},
                   [&](Pose&& p) { t.ego_poses.push_back(std::move(p)); });
  read_table<SampleData>(table("sample_data"),
                         {{"token", text(&SampleData::token)},
                          {"sample_token", text(&SampleData::sample_token)},
                          {"ego_pose_token", text(&SampleData::ego_pose_token)},
                          {"calibrated_sensor_token", text(&SampleData::calibrated_sensor_token)},
                          {"filename", text(&SampleData::filename)},
                          {"prev", text(&SampleData::prev)},
                          {"next", text(&SampleData::next)},
                          {"timestamp", integer(&SampleData::timestamp)},
                          {"is_key_frame", boolean(&SampleData::is_key_frame)}},
                         [&](SampleData&& s) {
                           if (lidar_top_calibrations.count(s.calibrated_sensor_token)) t.lidar.push_back(std::move(s));
                         });
  read_table<Sample>(table("sample"),
                     {{"token", text(&Sample::token)},
                      {"scene_token", text(&Sample::scene_token)},
                      {"prev", text(&Sample::prev)},
                      {"next", text(&Sample::next)},
                      {"timestamp", integer(&Sample::timestamp)}},
                     [&](Sample&& s) { t.samples.push_back(std::move(s)); });
  read_table<Scene>(table("scene"),
                    {{"token", text(&Scene::token)},
                     {"name", text(&Scene::name)},
                     {"first_sample_token", text(&Scene::first_sample_token)},
                     {"last_sample_token", text(&Scene::last_sample_token)},
                     {"nbr_samples", integer(&Scene::nbr_samples)}},
                    [&](Scene&& s) { t.scenes.push_back(std::move(s)); });
  read_table<Category>(table("category"),
                       {{"token", text(&Category::token)},
                        {"name", text(&Category::name)},
                        {"index", integer(&Category::index), /*required=*/false}},
                       [&](Category&& c) { t.categories.push_back(std::move(c)); });
  read_table<Instance>(table("instance"),
                       {{"token", text(&Instance::token)}, {"category_token", text(&Instance::category_token)}},
                       [&](Instance&& in) { t.instances.push_back(std::move(in)); });
  read_table<Annotation>(table("sample_annotation"),
                         {{"token", text(&Annotation::token)},
                          {"sample_token", text(&Annotation::sample_token)},
                          {"instance_token", text(&Annotation::instance_token)},
                          {"prev", text(&Annotation::prev)},
                          {"next", text(&Annotation::next)},
                          {"translation", vec3(&Annotation::translation)},
                          {"size", vec3(&Annotation::size)},
                          {"rotation", quat(&Annotation::rotation)}},
                         [&](Annotation&& a) { t.annotations.push_back(std::move(a)); });
  struct LidarsegRow {
    std::string sample_data_token, filename;
  };
  if (fs::exists(table("lidarseg")))
    read_table<LidarsegRow>(table("lidarseg"),
                            {{"sample_data_token", text(&LidarsegRow::sample_data_token)},
                             {"filename", text(&LidarsegRow::filename)}},
                            [&](LidarsegRow&& r) { t.lidarseg[r.sample_data_token] = r.filename; });

  // Indices and links; every token must resolve.
  t.sample_index = index_tokens(t.samples, table("sample"));
  t.lidar_index = index_tokens(t.lidar, table("sample_data"));
  t.instance_index = index_tokens(t.instances, table("instance"));
  const auto ego_index = index_tokens(t.ego_poses, table("ego_pose"));
  const auto cal_index = index_tokens(t.calibrations, table("calibrated_sensor"));
  const auto cat_index = index_tokens(t.categories, table("category"));
  index_tokens(t.scenes, table("scene"));
  index_tokens(t.annotations, table("sample_annotation"));
  const fs::path sdf = table("sample_data");
  auto chain = [&t](const std::unordered_map<std::string, int>& idx, const std::string& token) {
    if (token.empty()) return -1;
    auto it = idx.find(token);
    if (it == idx.end()) {
      ++t.dangling_links;
      return -1;
    }
    return it->second;
  };
  for (std::size_t i = 0; i < t.lidar.size(); ++i) {
    SampleData& s = t.lidar[i];
    s.ego_pose = resolve(ego_index, s.ego_pose_token, sdf, s.token, "ego_pose_token");
    s.calibrated_sensor = resolve(cal_index, s.calibrated_sensor_token, sdf, s.token, "calibrated_sensor_token");
    s.sample = resolve(t.sample_index, s.sample_token, sdf, s.token, "sample_token");
    s.prev_index = chain(t.lidar_index, s.prev);
    s.next_index = chain(t.lidar_index, s.next);
    if (s.is_key_frame) t.samples[std::size_t(s.sample)].lidar = int(i);
  }
  for (auto& in : t.instances)
    in.category = resolve(cat_index, in.category_token, table("instance"), in.token, "category_token");
  const fs::path af = table("sample_annotation");
  for (std::size_t i = 0; i < t.annotations.size(); ++i) {
    Annotation& a = t.annotations[i];
    a.instance = resolve(t.instance_index, a.instance_token, af, a.token, "instance_token");
    t.samples[std::size_t(resolve(t.sample_index, a.sample_token, af, a.token, "sample_token"))].annotations.push_back(
        int(i));
  }
  for (Sample& s : t.samples) {
    if (chain(t.sample_index, s.prev) < 0) s.prev.clear();
    if (chain(t.sample_index, s.next) < 0) s.next.clear();
  }
  if (t.dangling_links > 0)
    spdlog::warn("{}: {} prev/next links point to rows the tables do not hold (treated as chain ends)", dir.string(),
                 t.dangling_links);
  return t;
}

}  // namespace motionlab::data::nuscenes
