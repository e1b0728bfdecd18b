// The test data in the repository (tests/data, README there): every file listed in SHA256SUMS is present
// with its checksum, and no data file is left out of the list.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "core/fs.hpp"
#include "core/sha256.hpp"
#include "support/testing.hpp"

namespace fs = std::filesystem;
using namespace motionlab;

namespace {

std::map<std::string, std::string> listed() {
  std::map<std::string, std::string> out;
  std::istringstream in(read_file(test::test_data_dir() / "SHA256SUMS"));
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto sep = line.find("  ");
    EXPECT_EQ(sep, 64u) << "SHA256SUMS: malformed line '" << line << "'";
    if (sep != 64u) continue;
    EXPECT_TRUE(out.emplace(line.substr(66), line.substr(0, 64)).second) << "listed twice: " << line.substr(66);
  }
  return out;
}

// Data files below `root`, relative to it; the READMEs, licenses, the list itself and the archives (whose
// unpacked files are listed instead) are not data.
void collect(const fs::path& root, const fs::path& sub, std::set<std::string>& out) {
  if (!fs::exists(root / sub)) return;
  for (const auto& e : fs::recursive_directory_iterator(root / sub)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    if (name == "README.md" || name == "LICENSE.md" || name == "SHA256SUMS" || name.rfind(".", 0) == 0) continue;
    if (name.size() > 7 && name.compare(name.size() - 7, 7, ".tar.xz") == 0) continue;
    out.insert(fs::relative(e.path(), root).generic_string());
  }
}

}  // namespace

TEST(TestData, ChecksumsMatch) {
  const auto sums = listed();
  ASSERT_GE(sums.size(), 50u);
  for (const auto& [rel, want] : sums) {
    fs::path p;
    try {
      p = test::data_path(rel);
    } catch (const std::exception& e) {
      ADD_FAILURE() << e.what();
      continue;
    }
    EXPECT_EQ(sha256_hex(read_file(p)), want) << rel << " (" << p.string() << ") differs from SHA256SUMS";
  }
}

TEST(TestData, EveryDataFileIsListed) {
  const auto sums = listed();
  std::set<std::string> files;
  for (const char* sub : {"real", "golden", "spec"}) {
    collect(test::test_data_dir(), sub, files);
    collect(test::unpacked_test_data_dir(), sub, files);
  }
  for (const auto& f : files) EXPECT_TRUE(sums.count(f)) << f << " is not in tests/data/SHA256SUMS";
  // The golden checkpoint lives in an archive: its files must have been unpacked.
  EXPECT_TRUE(files.count("golden/reference-ckpt-seed1/weakmotionnet.pth"));
  EXPECT_TRUE(files.count("real/mmdet3d-semantickitti/sequences/00/velodyne/000000.bin"));
}

TEST(TestData, EachDatasetCarriesItsLicense) {
  for (const char* d : {"mmdet3d-nuscenes-tests", "mmdet3d-nuscenes-demo", "mmdet3d-lyft-tests", "mmdet3d-semantickitti"}) {
    const fs::path lic = test::test_data_dir() / "real" / d / "LICENSE.md";
    ASSERT_TRUE(fs::exists(lic)) << lic;
    EXPECT_NE(read_file(lic).find("CC BY-NC-SA"), std::string::npos) << lic;
  }
}
