// The motionlab executable as a user runs it: help, version, list, config show, and bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <sstream>

#include <cstring>

#include <fstream>

#include "core/fs.hpp"
#include "core/npy.hpp"
#include "core/strings.hpp"
#include "support/testing.hpp"

using namespace motionlab::test;

namespace {
std::string chain(const std::string& name) { return (test_data_dir() / "config/chain" / name).string(); }
}  // namespace

TEST(Cli, HelpListsTheSubcommands) {
  const auto r = run_motionlab({"--help"});
  EXPECT_EQ(r.exit_code, 0);
  for (const char* sub : {"list", "config"}) EXPECT_NE(r.out.find(sub), std::string::npos) << sub;
}

TEST(Cli, VersionNamesGitAndLibTorch) {
  const auto r = run_motionlab({"--version"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("motionlab 0.1.0 (git "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("LibTorch 1.13"), std::string::npos) << r.out;
  // What the build trains on: this CPU build, with Gloo (libgloo-dev, scripts/setup.sh) and no NCCL.
  EXPECT_NE(r.out.find("\ndevices: cpu (no GPU visible); data-parallel: gloo\n"), std::string::npos) << r.out;
  // The CPU, with the ISA oneDNN dispatches to.
  EXPECT_NE(r.out.find("\ncpu: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("; oneDNN "), std::string::npos) << r.out;
}

// `motionlab` is torch-free (it answers list, config, sweep plan, report, --help at once); the torch commands
// run in motionlab-torch beside it (src/cli/runtime_front.cpp).
std::filesystem::path torch_exe() { return std::filesystem::path(MOTIONLAB_BIN).parent_path() / "motionlab-torch"; }

TEST(CliFrontEnd, LoadsNoLibTorchWhileMotionlabTorchDoes) {
  const auto front = run_process({"/usr/bin/ldd", MOTIONLAB_BIN});
  ASSERT_EQ(front.exit_code, 0) << front.err;
  for (const char* lib : {"libtorch", "libc10", "libgomp", "libdnnl"})
    EXPECT_EQ(front.out.find(lib), std::string::npos) << lib << " in:\n" << front.out;
  const auto torch = run_process({"/usr/bin/ldd", torch_exe().string()});
  ASSERT_EQ(torch.exit_code, 0) << torch.err;
  EXPECT_NE(torch.out.find("libtorch"), std::string::npos) << torch.out;
}

TEST(CliFrontEnd, VersionIsTheSameAsMotionlabTorchsUnderAnIsaCap) {
  // The front end has no oneDNN to ask: it derives the level from the CPU flags and ONEDNN_MAX_CPU_ISA, as
  // oneDNN does when it loads. Both executables print the same three lines, with and without a cap.
  for (const std::string cap : {"", "AVX2", "SSE41", "ALL"}) {
    std::vector<std::string> env{"/usr/bin/env", "-u", "ONEDNN_MAX_CPU_ISA", "-u", "DNNL_MAX_CPU_ISA"};
    if (!cap.empty()) env.push_back("ONEDNN_MAX_CPU_ISA=" + cap);
    auto with = [&](const std::string& exe) {
      auto a = env;
      a.push_back(exe);
      a.push_back("--version");
      return run_process(a);
    };
    const auto f = with(MOTIONLAB_BIN), t = with(torch_exe().string());
    ASSERT_EQ(f.exit_code, 0) << f.err;
    ASSERT_EQ(t.exit_code, 0) << t.err;
    EXPECT_EQ(f.out, t.out) << "ONEDNN_MAX_CPU_ISA=" << cap;
    if (cap == "AVX2") EXPECT_NE(f.out.find("; oneDNN avx2;"), std::string::npos) << f.out;
  }
}

TEST(CliFrontEnd, ATorchCommandRunsInMotionlabTorchWithTheSameExitCodeAndErrors) {
  // A torch command's bad input: the same line and exit code from either executable (the front end's
  // exec keeps stdio and the exit code).
  TempDir tmp;
  const std::vector<std::string> args{"model", "summary", "--model", "no_such_net"};
  const auto f = run_motionlab(args);
  std::vector<std::string> direct{torch_exe().string()};
  direct.insert(direct.end(), args.begin(), args.end());
  const auto t = run_process(direct);
  EXPECT_EQ(f.exit_code, 2) << f.err;
  EXPECT_EQ(f.exit_code, t.exit_code);
  EXPECT_EQ(f.err, t.err);
  EXPECT_EQ(f.err_lines().size(), 1u) << f.err;
  // And its output (a layer table: the LibTorch network was built).
  const auto ok = run_motionlab({"model", "summary", "--model", "motionnet", "--profile", "tiny"});
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("parameters: "), std::string::npos) << ok.out;
}

TEST(CliFrontEnd, WithoutMotionlabTorchTheTorchFreeCommandsWorkAndATorchOneSaysWhatIsMissing) {
  TempDir tmp;
  const auto lone = tmp / "motionlab";
  std::filesystem::copy_file(MOTIONLAB_BIN, lone);
  std::filesystem::permissions(lone, std::filesystem::perms::owner_all);
  const auto list = run_process({lone.string(), "list", "penalty"});
  EXPECT_EQ(list.exit_code, 0) << list.err;
  EXPECT_NE(list.out.find("penalty:\n"), std::string::npos) << list.out;
  const auto help = run_process({lone.string(), "train", "--help"});
  EXPECT_EQ(help.exit_code, 0) << help.err;
  EXPECT_NE(help.out.find("--nproc"), std::string::npos) << help.out;
  // A usage error is the parser's, before any exec.
  EXPECT_EQ(run_process({lone.string(), "train"}).exit_code, 2);
  const auto r = run_process({lone.string(), "model", "summary", "--model", "motionnet"});
  EXPECT_EQ(r.exit_code, 1);
  ASSERT_EQ(r.err_lines().size(), 1u) << r.err;
  EXPECT_NE(r.err.find((tmp / "motionlab-torch").string() + " (installed beside motionlab) is missing"), std::string::npos) << r.err;
  EXPECT_EQ(tmp.listing(), std::vector<std::string>{"motionlab"});
}

TEST(Cli, ListPrintsRegistries) {
  const auto r = run_motionlab({"list"});
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("profile:\n  cpu"), std::string::npos) << r.out;
  // Every registry is listed, and each can be listed alone.
  for (const char* kind : {"profile", "penalty", "loss", "model", "method", "synth profile", "ground"}) {
    EXPECT_NE(r.out.find(std::string(kind) + ":\n"), std::string::npos) << kind;
    const auto one = run_motionlab({"list", kind});
    EXPECT_EQ(one.exit_code, 0) << kind << ": " << one.err;
    EXPECT_EQ(one.out.rfind(std::string(kind) + ":\n", 0), 0u) << one.out;
  }
  EXPECT_NE(run_motionlab({"list", "method"}).out.find("weakmotion_fb"), std::string::npos);
  EXPECT_NE(run_motionlab({"list", "method"}).out.find("motionnet"), std::string::npos);
  EXPECT_NE(run_motionlab({"list", "ground"}).out.find("zones"), std::string::npos);
  const auto bad = run_motionlab({"list", "nonsense"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_EQ(bad.err_lines().size(), 1u);
}

// `data ground` takes the data.ground keys as its flags, from their one declaration: every key `config
// keys` lists under data.ground has its flag (max_angle_deg -> --max-angle), and a flag takes what the key takes.
TEST(Cli, DataGroundTakesEveryGroundKeyAsAFlag) {
  const auto keys = run_motionlab({"config", "keys"});
  ASSERT_EQ(keys.exit_code, 0) << keys.err;
  const auto help = run_motionlab({"data", "ground", "--help"});
  ASSERT_EQ(help.exit_code, 0) << help.err;
  std::istringstream in(keys.out);
  int n = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("data.ground.", 0) != 0) continue;
    std::string key = line.substr(12, line.find_first_of(" \t") - 12);
    if (key.size() > 4 && key.compare(key.size() - 4, 4, "_deg") == 0) key.resize(key.size() - 4);
    std::replace(key.begin(), key.end(), '_', '-');
    EXPECT_NE(help.out.find("--" + key + " "), std::string::npos) << "--" << key << "\n" << help.out;
    ++n;
  }
  EXPECT_GE(n, 17);
}

TEST(Cli, NoSubcommandIsUsageError) {
  const auto r = run_motionlab({});
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err_lines().size(), 1u) << r.err;
  const auto u = run_motionlab({"frobnicate"});
  EXPECT_EQ(u.exit_code, 2);
  EXPECT_EQ(u.err_lines().size(), 1u) << u.err;
}

TEST(Cli, ConfigShowMergesChainAndOverridesWithStableIds) {
  const auto a = run_motionlab({"config", "show", chain("exp.yaml"), "train.epochs=5", "model.width=0.25"});
  ASSERT_EQ(a.exit_code, 0) << a.err;
  EXPECT_NE(a.out.find("method: \"selfmotion_ng\""), std::string::npos) << a.out;  // two bases down
  EXPECT_NE(a.out.find("  epochs: 5\n"), std::string::npos);                      // override
  EXPECT_NE(a.out.find("  width: 0.25\n"), std::string::npos);                    // override
  EXPECT_NE(a.out.find("  batch_size: 8\n"), std::string::npos);                  // from common.yaml
  EXPECT_NE(a.out.find("  x_range: [-16.0,16.0]\n"), std::string::npos);          // from extra/more.yaml
  EXPECT_NE(a.out.find("  num_frames: 5\n"), std::string::npos);                  // default
  const auto lines = motionlab::split(motionlab::trim(a.out), '\n');
  ASSERT_GE(lines.size(), 2u);
  const std::string run_line = lines[lines.size() - 2], group_line = lines.back();
  ASSERT_EQ(run_line.rfind("run_id: ", 0), 0u) << run_line;
  ASSERT_EQ(group_line.rfind("group_id: ", 0), 0u) << group_line;
  EXPECT_EQ(run_line.size(), 8u + 64u);
  EXPECT_EQ(group_line.size(), 10u + 64u);

  const auto b = run_motionlab({"config", "show", chain("exp.yaml"), "train.epochs=5", "model.width=0.25"});
  EXPECT_EQ(a.out, b.out);

  const auto s = run_motionlab({"config", "show", chain("exp.yaml"), "train.epochs=5", "model.width=0.25", "seed=11"});
  ASSERT_EQ(s.exit_code, 0);
  const auto sl = motionlab::split(motionlab::trim(s.out), '\n');
  EXPECT_NE(sl[sl.size() - 2], run_line);
  EXPECT_EQ(sl.back(), group_line);
}

// Each malformed config gives exit code 2, one stderr line naming the file and the key, and writes nothing.
struct BadCase {
  std::string name;
  std::vector<std::pair<std::string, std::string>> files;  // written into the temp folder
  std::string config;                                       // the file passed on the command line
  std::vector<std::string> overrides;
  std::vector<std::string> expect;  // substrings of the one error line ("$D" = the folder)
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class CliBadConfig : public ::testing::TestWithParam<BadCase> {};

TEST_P(CliBadConfig, OneLineExitTwoNothingWritten) {
  const BadCase& c = GetParam();
  TempDir d, cwd;
  for (const auto& [name, text] : c.files) {
    if (text == "<dir>") std::filesystem::create_directories(d / name);
    else d.write(name, text);
  }
  const auto before = d.listing();
  std::vector<std::string> args = {"config", "show", (d / c.config).string()};
  args.insert(args.end(), c.overrides.begin(), c.overrides.end());
  const auto r = run_motionlab(args, cwd.path());
  EXPECT_EQ(r.exit_code, 2) << r.err;
  const auto lines = r.err_lines();
  ASSERT_EQ(lines.size(), 1u) << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  for (std::string e : c.expect) {
    const auto pos = e.find("$D");
    if (pos != std::string::npos) e.replace(pos, 2, d.path().string());
    EXPECT_NE(lines[0].find(e), std::string::npos) << "missing '" << e << "' in: " << lines[0];
  }
  EXPECT_EQ(d.listing(), before);
  EXPECT_TRUE(cwd.listing().empty());
}

INSTANTIATE_TEST_SUITE_P(
    Malformed, CliBadConfig,
    ::testing::Values(
        BadCase{"unknown_key", {{"c.yaml", "train:\n  epoch: 3\n"}}, "c.yaml", {},
                {"$D/c.yaml:2: train.epoch: unknown key (did you mean 'train.epochs'?)"}},
        BadCase{"wrong_type", {{"c.yaml", "train:\n  epochs: many\n"}}, "c.yaml", {},
                {"$D/c.yaml:2: train.epochs: expected an integer"}},
        BadCase{"out_of_range", {{"c.yaml", "train:\n  lr: -0.1\n"}}, "c.yaml", {},
                {"$D/c.yaml:2: train.lr: expected a number in (0, 1], got '-0.1'"}},
        BadCase{"missing_base", {{"c.yaml", "base: nowhere.yaml\n"}}, "c.yaml", {},
                {"$D/c.yaml:1: base: no such file 'nowhere.yaml'"}},
        BadCase{"base_cycle", {{"c.yaml", "base: d.yaml\n"}, {"d.yaml", "base: c.yaml\n"}}, "c.yaml", {},
                {"$D/d.yaml:1: base: inheritance cycle c.yaml -> d.yaml -> c.yaml"}},
        BadCase{"bad_override_syntax", {{"c.yaml", "seed: 1\n"}}, "c.yaml", {"train.epochs"},
                {"$D/c.yaml: override 'train.epochs': bad override syntax"}},
        BadCase{"override_unknown_key", {{"c.yaml", "seed: 1\n"}}, "c.yaml", {"train.epoch=4"},
                {"$D/c.yaml: override 'train.epoch=4': train.epoch: unknown key (did you mean 'train.epochs'?)"}},
        BadCase{"override_wrong_type", {{"c.yaml", "seed: 1\n"}}, "c.yaml", {"data.num_frames=five"},
                {"$D/c.yaml: override 'data.num_frames=five': data.num_frames: expected an integer"}},
        BadCase{"non_mapping", {{"c.yaml", "- 1\n- 2\n"}}, "c.yaml", {},
                {"$D/c.yaml", "expected a mapping of keys at the top level, got a list"}},
        BadCase{"empty_file", {{"c.yaml", ""}}, "c.yaml", {}, {"$D/c.yaml: empty config file"}},
        BadCase{"duplicate_key", {{"c.yaml", "seed: 1\ntrain:\n  epochs: 2\n  epochs: 3\n"}}, "c.yaml", {},
                {"$D/c.yaml:4: train.epochs: duplicate key (first defined at line 3)"}},
        BadCase{"invalid_utf8", {{"c.yaml", "seed: 1\nmethod: \"ab\xC3\x28\"\n"}}, "c.yaml", {},
                {"$D/c.yaml:2: invalid UTF-8"}},
        BadCase{"directory", {{"c.yaml", "<dir>"}}, "c.yaml", {}, {"$D/c.yaml: is a directory"}},
        BadCase{"missing_file", {}, "c.yaml", {}, {"$D/c.yaml: no such file"}},
        BadCase{"unknown_choice", {{"c.yaml", "method: selfmotion\n"}}, "c.yaml", {},
                {"$D/c.yaml:1: method: expected one of", "(did you mean 'selfmotion_ng'?)"}},
        BadCase{"syntax_error", {{"c.yaml", "train: {epochs: 3\n"}}, "c.yaml", {},
                {"$D/c.yaml:", "YAML syntax error"}},
        BadCase{"error_in_base", {{"c.yaml", "base: b.yaml\n"}, {"b.yaml", "seed: 1\ntrain:\n  gamma: 2\n"}}, "c.yaml",
                {}, {"$D/b.yaml:3: train.gamma: expected a number in (0, 1]"}}),
    [](const ::testing::TestParamInfo<BadCase>& i) { return i.param.name; });

TEST(CliData, GroundOnTheRealSweepWritesOneBytePerPoint) {
  TempDir d;
  const std::string sweep = (data_path("real/mmdet3d-nuscenes-demo/"
                                            "n015-2018-07-24-11-22-45+0800__LIDAR_TOP__1532402927647951.pcd.bin"))
                                .string();
  const auto r = run_motionlab({"data", "ground", "--points", sweep, "--out", (d / "mask.npy").string()});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("34688 points"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("plane: "), std::string::npos) << r.out;
  const std::string bytes = motionlab::read_file(d / "mask.npy");
  EXPECT_EQ(bytes.size() % 64, 34688u % 64);  // 64-byte aligned header + one byte per point
  d.write("odd.pcd.bin", std::string(39, '\0'));
  const auto bad = run_motionlab({"data", "ground", "--points", (d / "odd.pcd.bin").string(), "--out",
                                  (d / "m2.npy").string()});
  EXPECT_EQ(bad.exit_code, 2);
  ASSERT_EQ(bad.err_lines().size(), 1u);
  EXPECT_NE(bad.err.find("odd.pcd.bin: 39 bytes is not a whole number of 20-byte points"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(d / "m2.npy"));
}

// A user scores a segmenter on their own labelled scan: --method, --metrics LABELS.npy; bad input is one line.
TEST(CliData, GroundScoresASegmenterAgainstPerPointLabels) {
  TempDir d;
  const std::string dir = data_path("real/mmdet3d-semantickitti/sequences/00/").string();
  const std::string scan = dir + "velodyne/000000.bin";
  // The labels as a 0/1 npy (ground = road, parking, sidewalk, other-ground, lane marking, terrain).
  const std::string raw = motionlab::read_file(dir + "labels/000000.label");
  motionlab::NpyArray labels = motionlab::NpyArray::zeros(motionlab::DType::kUInt8, {std::int64_t(raw.size() / 4)});
  for (std::size_t i = 0; i < raw.size() / 4; ++i) {
    std::uint32_t l;
    std::memcpy(&l, raw.data() + 4 * i, 4);
    const std::uint32_t c = l & 0xFFFF;
    labels.data[i] = c == 40 || c == 44 || c == 48 || c == 49 || c == 60 || c == 72;
  }
  motionlab::write_npy(d / "labels.npy", labels);
  for (const char* method : {"ransac", "zones"}) {
    const auto r = run_motionlab({"data", "ground", "--method", method, "--points", scan, "--out", (d / "m.npy").string(),
                                  "--metrics", (d / "labels.npy").string()});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_NE(r.out.find("124668 points"), std::string::npos) << r.out;
    const auto at = r.out.find("all points: IoU ");
    ASSERT_NE(at, std::string::npos) << r.out;
    EXPECT_GE(std::stod(r.out.substr(at + 16, 6)), std::string(method) == "zones" ? 0.90 : 0.849) << r.out;
  }
  auto expect_refused = [&](std::vector<std::string> args, const std::string& what) {
    const auto r = run_motionlab(args);
    EXPECT_EQ(r.exit_code, 2) << what;
    EXPECT_EQ(r.err_lines().size(), 1u) << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
    EXPECT_FALSE(std::filesystem::exists(d / "x.npy"));
  };
  expect_refused({"data", "ground", "--method", "patchwork", "--points", scan, "--out", (d / "x.npy").string()},
                 "--method: unknown ground segmenter 'patchwork'");
  motionlab::write_npy(d / "short.npy", motionlab::NpyArray::zeros(motionlab::DType::kUInt8, {10}));
  expect_refused({"data", "ground", "--points", scan, "--out", (d / "x.npy").string(), "--metrics", (d / "short.npy").string()},
                 "short.npy: shape (10,), expected (124668,)");
  d.write("empty.pcd.bin", "");
  expect_refused({"data", "ground", "--points", (d / "empty.pcd.bin").string(), "--out", (d / "x.npy").string()},
                 "empty.pcd.bin: empty sweep");
  // A bad ground key of the data config: file, key and range.
  d.write("c.yaml", "base: " + (source_dir() / "experiments/tiny/weakmotion_ng.yaml").string() +
                        "\ndata:\n  ground: {distance: -1}\n");
  expect_refused({"config", "show", (d / "c.yaml").string()}, "c.yaml:3: data.ground.distance: expected a number in (0, 10]");
  expect_refused({"config", "show", (d / "c.yaml").string(), "data.ground.method=patch"}, "data.ground.method");
}
