#include "data/splits.hpp"

#include <set>
#include <sstream>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "core/resources.hpp"
#include "core/strings.hpp"

namespace fs = std::filesystem;

namespace motionlab::data {

const std::vector<int>& Splits::get(const std::string& split) const {
  auto it = scenes.find(split);
  if (it == scenes.end()) {
    std::vector<std::string> names;
    for (const auto& [k, v] : scenes) names.push_back(k);
    throw InputError(source.string() + ": no split '" + split + "' (has: " + join(names, ", ") + ")");
  }
  return it->second;
}

Splits read_splits(const fs::path& path) {
  Splits s;
  s.source = path;
  std::istringstream in(read_file(path));
  std::string line;
  int lineno = 0;
  std::set<int> seen;
  while (std::getline(in, line)) {
    ++lineno;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto colon = line.find(':');
    auto fail = [&](const std::string& what) {
      throw InputError(path.string() + ":" + std::to_string(lineno) + ": " + what);
    };
    if (colon == std::string::npos) fail("expected 'name: index index ...'");
    std::string name = line.substr(0, colon);
    name.erase(0, name.find_first_not_of(" \t"));
    name.erase(name.find_last_not_of(" \t") + 1);
    if (name.empty()) fail("empty split name");
    if (s.scenes.count(name)) fail("split '" + name + "' listed twice");
    std::istringstream items(line.substr(colon + 1));
    std::string item;
    auto& list = s.scenes[name];
    while (items >> item) {
      char* end = nullptr;
      const long v = std::strtol(item.c_str(), &end, 10);
      if (*end != '\0' || v < 0 || v > 10000000) fail("'" + item + "' is not a scene index");
      if (!seen.insert(int(v)).second) fail("scene " + item + " is in two splits");
      list.push_back(int(v));
    }
    if (list.empty()) fail("split '" + name + "' lists no scenes");
  }
  if (s.scenes.empty()) throw InputError(path.string() + ": no splits in the file");
  return s;
}

fs::path splits_file_for(const fs::path& root, const std::string& version) {
  if (fs::exists(root / "splits.txt")) return root / "splits.txt";
  if (version == "v1.0-trainval") return resource_path("data/splits/nuscenes_motionnet.txt");
  throw InputError(root.string() + ": no splits.txt, and no built-in split for version '" + version + "'");
}

}  // namespace motionlab::data
