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
