#include "data/nuscenes/tables.hpp"

#include <simdjson.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <fstream>
#include <functional>
#include <unordered_set>

#include "core/error.hpp"

namespace fs = std::filesystem;
namespace od = simdjson::ondemand;

namespace motionlab::data::nuscenes {

namespace {

// Streams the rows of one table (a JSON array of objects), calling `row(object, index)` for each. The file
// is read in blocks and each record is parsed on its own, so memory stays at one block plus the records
// kept, whatever the table's size (sample_data.json of trainval is hundreds of MB).
void for_each_row(const fs::path& file, const std::function<void(od::object&, std::size_t)>& row) {
  if (!fs::exists(file)) throw InputError(file.string() + ": missing table");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(file.string() + ": cannot read the table");
  constexpr std::size_t kBlock = 1 << 22;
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

// The fields a row had (a handful: a flat list beats a hash set).
struct Seen {
  std::vector<std::string_view> keys;
  void emplace(std::string_view k) { keys.push_back(k); }
  bool count(std::string_view k) const { return std::find(keys.begin(), keys.end(), k) != keys.end(); }
};

// Fields a row must have: checked after the row is read.
void require(const Row& r, const Seen& seen, std::initializer_list<const char*> fields) {
  for (const char* f : fields)
    if (!seen.count(f)) r.bad(f, "is missing");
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
  std::unordered_map<std::string, std::string> channel_of_sensor;
  {
    const fs::path f = table("sensor");
    for_each_row(f, [&](od::object& o, std::size_t i) {
      Row r{f, i};
      std::string token, channel;
      Seen seen;
      for (auto field : o) {
        const std::string_view k = field.unescaped_key();
        if (k == "token") token = r.str(field.value(), k);
        else if (k == "channel") channel = r.str(field.value(), k);
        else continue;
        seen.emplace(k);
      }
      require(r, seen, {"token", "channel"});
      channel_of_sensor[token] = channel;
    });
  }
  std::unordered_set<std::string> lidar_top_calibrations;
  {
    const fs::path f = table("calibrated_sensor");
    for_each_row(f, [&](od::object& o, std::size_t i) {
      Row r{f, i};
      Pose p;
      std::string sensor;
      Seen seen;
      for (auto field : o) {
        const std::string_view k = field.unescaped_key();
        if (k == "token") p.token = r.str(field.value(), k);
        else if (k == "sensor_token") sensor = r.str(field.value(), k);
        else if (k == "translation") p.translation = r.numbers<3>(field.value(), k);
        else if (k == "rotation") p.rotation = r.numbers<4>(field.value(), k);
        else continue;
        seen.emplace(k);
      }
      require(r, seen, {"token", "sensor_token", "translation", "rotation"});
      auto it = channel_of_sensor.find(sensor);
      if (it == channel_of_sensor.end())
        throw InputError(f.string() + ": row " + p.token + ": sensor_token '" + sensor + "' does not resolve");
      if (it->second == "LIDAR_TOP") {
        lidar_top_calibrations.insert(p.token);
        t.calibrations.push_back(p);
      }
    });
  }
  {
    const fs::path f = table("ego_pose");
    for_each_row(f, [&](od::object& o, std::size_t i) {
      Row r{f, i};
      Pose p;
      Seen seen;
      for (auto field : o) {
        const std::string_view k = field.unescaped_key();
        if (k == "token") p.token = r.str(field.value(), k);
        else if (k == "translation") p.translation = r.numbers<3>(field.value(), k);
        else if (k == "rotation") p.rotation = r.numbers<4>(field.value(), k);
        else continue;
        seen.emplace(k);
      }
      require(r, seen, {"token", "translation", "rotation"});
      t.ego_poses.push_back(std::move(p));
    });
  }
  {
    const fs::path f = table("sample_data");
    for_each_row(f, [&](od::object& o, std::size_t i) {
      Row r{f, i};
      SampleData s;
      Seen seen;
      for (auto field : o) {
        const std::string_view k = field.unescaped_key();
        if (k == "token") s.token = r.str(field.value(), k);
        else if (k == "sample_token") s.sample_token = r.str(field.value(), k);
        else if (k == "ego_pose_token") s.ego_pose_token = r.str(field.value(), k);
        else if (k == "calibrated_sensor_token") s.calibrated_sensor_token = r.str(field.value(), k);
        else if (k == "filename") s.filename = r.str(field.value(), k);
        else if (k == "prev") s.prev = r.str(field.value(), k);
        else if (k == "next") s.next = r.str(field.value(), k);
        else if (k == "timestamp") s.timestamp = r.integer(field.value(), k);
        else if (k == "is_key_frame") {
          bool b;
          if (field.value().get_bool().get(b)) r.bad(k, "must be true or false");
          s.is_key_frame = b;
        } else {
          continue;
        }
        seen.emplace(k);
      }
      require(r, seen, {"token", "sample_token", "ego_pose_token", "calibrated_sensor_token", "filename", "prev",
                        "next", "timestamp", "is_key_frame"});
      if (lidar_top_calibrations.count(s.calibrated_sensor_token)) t.lidar.push_back(std::move(s));
    });
  }
  {
    const fs::path f = table("sample");
    for_each_row(f, [&](od::object& o, std::size_t i) {
      Row r{f, i};
      Sample s;
      Seen seen;
      for (auto field : o) {
        const std::string_view k = field.unescaped_key();
        if (k == "token") s.token = r.str(field.value(), k);
        else if (k == "scene_token") s.scene_token = r.str(field.value(), k);
        else if (k == "prev") s.prev = r.str(field.value(), k);
        else if (k == "next") s.next = r.str(field.value(), k);
        else if (k == "timestamp") s.timestamp = r.integer(field.value(), k);
        else continue;
        seen.emplace(k);
      }
      require(r, seen, {"token", "scene_token", "prev", "next", "timestamp"});
      t.samples.push_back(std::move(s));
    });
  }
  {
    const fs::path f = table("scene");
    for_each_row(f, [&](od::object& o, std::size_t i) {
      Row r{f, i};
      Scene s;
      Seen seen;
      for (auto field : o) {
        const std::string_view k = field.unescaped_key();
        if (k == "token") s.token = r.str(field.value(), k);
        else if (k == "name") s.name = r.str(field.value(), k);
        else if (k == "first_sample_token") s.first_sample_token = r.str(field.value(), k);
        else if (k == "last_sample_token") s.last_sample_token = r.str(field.value(), k);
        else if (k == "nbr_samples") s.nbr_samples = int(r.integer(field.value(), k));
        else continue;
        seen.emplace(k);
      }
      require(r, seen, {"token", "name", "first_sample_token", "last_sample_token", "nbr_samples"});
      t.scenes.push_back(std::move(s));
    });
  }
  {
    const fs::path f = table("category");
    for_each_row(f, [&](od::object& o, std::size_t i) {
      Row r{f, i};
      Category c;
      Seen seen;
      for (auto field : o) {
        const std::string_view k = field.unescaped_key();
        if (k == "token") c.token = r.str(field.value(), k);
        else if (k == "name") c.name = r.str(field.value(), k);
        else if (k == "index") c.index = int(r.integer(field.value(), k));
        else continue;
        seen.emplace(k);
      }
      require(r, seen, {"token", "name"});
      t.categories.push_back(std::move(c));
    });
  }
  {
    const fs::path f = table("instance");
    for_each_row(f, [&](od::object& o, std::size_t i) {
      Row r{f, i};
      Instance in;
      Seen seen;
      for (auto field : o) {
        const std::string_view k = field.unescaped_key();
        if (k == "token") in.token = r.str(field.value(), k);
        else if (k == "category_token") in.category_token = r.str(field.value(), k);
        else continue;
        seen.emplace(k);
      }
      require(r, seen, {"token", "category_token"});
      t.instances.push_back(std::move(in));
    });
  }
  {
    const fs::path f = table("sample_annotation");
    for_each_row(f, [&](od::object& o, std::size_t i) {
      Row r{f, i};
      Annotation a;
      Seen seen;
      for (auto field : o) {
        const std::string_view k = field.unescaped_key();
        if (k == "token") a.token = r.str(field.value(), k);
        else if (k == "sample_token") a.sample_token = r.str(field.value(), k);
        else if (k == "instance_token") a.instance_token = r.str(field.value(), k);
        else if (k == "prev") a.prev = r.str(field.value(), k);
        else if (k == "next") a.next = r.str(field.value(), k);
        else if (k == "translation") a.translation = r.numbers<3>(field.value(), k);
        else if (k == "size") a.size = r.numbers<3>(field.value(), k);
        else if (k == "rotation") a.rotation = r.numbers<4>(field.value(), k);
        else continue;
        seen.emplace(k);
      }
      require(r, seen, {"token", "sample_token", "instance_token", "prev", "next", "translation", "size", "rotation"});
      t.annotations.push_back(std::move(a));
    });
  }
  const fs::path lidarseg = table("lidarseg");
  if (fs::exists(lidarseg)) {
    for_each_row(lidarseg, [&](od::object& o, std::size_t i) {
      Row r{lidarseg, i};
      std::string sd, file;
      Seen seen;
      for (auto field : o) {
        const std::string_view k = field.unescaped_key();
        if (k == "sample_data_token") sd = r.str(field.value(), k);
        else if (k == "filename") file = r.str(field.value(), k);
        else continue;
        seen.emplace(k);
      }
      require(r, seen, {"sample_data_token", "filename"});
      t.lidarseg[sd] = file;
    });
  }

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
