// The bad-input catalogue: every way a user (or a crashed job, or a full disk) hands motionlab a wrong
// command, file or value. Each case runs the real executable in one shared sandbox (its working folder, so
// default outputs like results/ and report/ would land there) and must
//   - exit 2 (bad input) or 1 (a runtime failure), never crash or hang,
//   - print exactly one line on stderr, "error: ...", naming the file and the field (or flag, or key),
//   - leave the sandbox exactly as it was: no file or folder created (no empty results database, no empty
//     report folder), none changed or removed (earlier results untouched).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <map>

#include "core/fs.hpp"
#include "core/npy.hpp"
#include "core/sha256.hpp"
#include "core/strings.hpp"
#include "store/store.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::test;
namespace fs = std::filesystem;

namespace {

// Path -> content hash ("dir" for folders, the link target for links) of everything below `root`.
std::map<std::string, std::string> snapshot(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    const auto rel = fs::relative(it->path(), root).string();
    if (it->is_symlink()) out[rel] = "link:" + fs::read_symlink(it->path()).string();
    else if (it->is_directory()) out[rel] = "dir";
    else if (it->file_size() > (1 << 16))  // large inputs (checkpoints): size and modification time
      out[rel] = std::to_string(it->file_size()) + "@" + std::to_string(it->last_write_time().time_since_epoch().count());
    else out[rel] = sha256_hex(read_file(it->path()));
  }
  return out;
}

std::string describe_changes(const std::map<std::string, std::string>& before, const std::map<std::string, std::string>& after) {
  std::string s;
  for (const auto& [k, v] : after) {
    const auto it = before.find(k);
    if (it == before.end()) s += " created " + k + ";";
    else if (it->second != v) s += " changed " + k + ";";
  }
  for (const auto& [k, v] : before)
    if (!after.count(k)) s += " removed " + k + ";";
  return s;
}

void write_floats(const fs::path& p, const std::vector<float>& v) {
  std::ofstream f(p, std::ios::binary);
  f.write(reinterpret_cast<const char*>(v.data()), std::streamsize(v.size() * sizeof(float)));
}

struct Case {
  std::string name;
  std::vector<std::string> args;  // "{T}" is replaced by the sandbox, "{D}" by the tiny synthetic dataset
  int code = 2;
  std::vector<std::string> must;  // substrings of the one stderr line (the file and the field)
};

class BadInput : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    const fs::path t = dir_->path();
    const fs::path ds = synth_fixture();
    const std::string tiny = (source_dir() / "experiments/tiny/weakmotion_fb.yaml").string();
    const TempDir& d = *dir_;

    // Configs.
    d.write("good.yaml", "base: " + tiny + "\ndata: {dataset: " + ds.string() + "}\n");
    d.write("unknown_key.yaml", "base: " + tiny + "\ntrain: {epochz: 3}\n");
    d.write("wrong_type.yaml", "base: " + tiny + "\ntrain: {epochs: many}\n");
    d.write("syntax.yaml", "base: " + tiny + "\ntrain: {epochs: [1, 2\n");
    d.write("empty.yaml", "");
    d.write("missing_base.yaml", "base: nowhere/else.yaml\n");
    d.write("bad_method.yaml", "base: " + tiny + "\nmethod: weakmotion_xx\n");
    d.write("bad_ground.yaml", "base: " + tiny + "\ndata: {ground: {distance: -1}}\n");
    fs::create_directories(t / "a_folder.yaml");
    // Sweep specs.
    const std::string spec_base = "base: " + (t / "good.yaml").string() + "\n";
    d.write("spec_unknown_key.yaml", "name: s\n" + spec_base + "seeds: [0]\nsedes: [1]\n");
    d.write("spec_bad_axis.yaml", "name: s\n" + spec_base + "axes:\n  - grid: {train.epochz: [1, 2]}\n");
    d.write("spec_no_name.yaml", spec_base + "seeds: [0]\n");
    d.write("spec_axes_map.yaml", "name: s\n" + spec_base + "axes: {grid: {train.epochs: [1, 2]}}\n");
    d.write("spec_seeds.yaml", "name: s\n" + spec_base + "seeds: zero\n");
    d.write("spec_missing_base.yaml", "name: s\nbase: nowhere.yaml\n");
    d.write("spec_ok.yaml", "name: ok\n" + spec_base + "seeds: [0]\n");
    // A results database with a recorded sweep, one of a newer schema, and one that is not SQLite.
    {
      store::Store db(t / "results/motionlab.sqlite");
      db.upsert_sweep("recorded", nlohmann::json{{"name", "recorded"}});
    }
    fs::remove(t / "results/motionlab.sqlite-wal");
    fs::remove(t / "results/motionlab.sqlite-shm");
    store::create_database_at_schema(t / "newer.sqlite", store::kSchemaVersion);
    {
      std::fstream f(t / "newer.sqlite", std::ios::in | std::ios::out | std::ios::binary);
      f.seekp(60);  // the header's user_version (big-endian)
      const char v[4] = {0, 0, 0, 99};
      f.write(v, 4);
    }
    d.write("garbage.sqlite", "this is not a database, just some text that is longer than one hundred bytes......................\n");
    // Point files: empty, cut inside a point, NaN and Inf coordinates, a good one.
    d.write("empty.pcd.bin", "");
    write_floats(t / "cut.pcd.bin", {1, 2, -1.5f, 0, 0, 3, 4});
    std::vector<float> pts;
    for (int i = 0; i < 200; ++i) pts.insert(pts.end(), {float(i % 20) - 10, float(i / 20) - 5, -1.8f, 1, float(i % 32)});
    write_floats(t / "good.pcd.bin", pts);
    auto nan_pts = pts;
    nan_pts[5 * 7 + 1] = std::numeric_limits<float>::quiet_NaN();
    write_floats(t / "nan.pcd.bin", nan_pts);
    auto inf_pts = pts;
    inf_pts[5 * 9 + 2] = std::numeric_limits<float>::infinity();
    write_floats(t / "inf.pcd.bin", inf_pts);
    // Label arrays: another length, another dtype, cut short, not an .npy at all.
    write_npy(t / "labels_short.npy", NpyArray::zeros(DType::kUInt8, {150}));
    write_npy(t / "labels_f32.npy", NpyArray::zeros(DType::kFloat32, {200}));
    {
      const std::string full = serialize_npy(NpyArray::zeros(DType::kUInt8, {200}));
      d.write("labels_cut.npy", full.substr(0, full.size() - 50));
    }
    d.write("labels_text.npy", "0 1 1 0 1\n");
    // Evaluation inputs: the golden set, one with a NaN prediction, one with a cut file.
    const auto golden = data_path("golden/reference-seed0");
    for (const std::string sub : {"eval_nan", "eval_cut"})
      for (const char* f : {"eval_gt_disp.npy", "eval_valid.npy", "eval_non_empty.npy", "eval_pred_disp_0p5s.npy"})
        d.write(sub + "/" + f, read_file(golden / f));
    {
      NpyArray p = read_npy(golden / "eval_pred_disp_0p5s.npy");
      p.as<float>()[123] = std::numeric_limits<float>::quiet_NaN();
      write_npy(t / "eval_nan/eval_pred_disp_0p5s.npy", p);
      const std::string g = read_file(golden / "eval_gt_disp.npy");
      d.write("eval_cut/eval_gt_disp.npy", g.substr(0, g.size() / 2));
    }
    // Loss inputs with a misshapen array.
    for (const char* f : {"pc_past.npy", "pc_current.npy", "pc_future.npy", "disp_pred.npy", "non_empty_map.npy"})
      d.write(std::string("loss_in/") + f, read_file(golden / f));
    write_npy(t / "loss_in/disp_pred.npy", NpyArray::zeros(DType::kFloat32, {3, 3}));
    // A model checkpoint, a cut copy, and BEV inputs.
    const auto ckpt_dir = data_path("golden/reference-ckpt-seed1");
    const std::string pth = read_file(ckpt_dir / "weakmotionnet.pth");
    d.write("cut.pth", pth.substr(0, pth.size() / 3));
    const auto imp = run_motionlab({"model", "import", "--from", (ckpt_dir / "weakmotionnet.pth").string(), "--model",
                                    "weakmotionnet", "--out", (t / "wm.ckpt").string()});
    ASSERT_EQ(imp.exit_code, 0) << imp.err;
    {
      const std::string c = read_file(t / "wm.ckpt");
      d.write("wm_cut.ckpt", c.substr(0, c.size() / 2));
    }
    const NpyArray occupancy = read_npy(ckpt_dir / "bev.npy");  // uint8: a float32 copy with a few Inf cells
    NpyArray bev = NpyArray::zeros(DType::kFloat32, occupancy.shape);
    for (std::int64_t i = 0; i < bev.numel(); ++i) bev.as<float>()[i] = float(occupancy.as<std::uint8_t>()[i]);
    for (std::int64_t i = 0; i < 10; ++i) bev.as<float>()[i * 97] = std::numeric_limits<float>::infinity();
    write_npy(t / "bev_inf.npy", bev);
    // A copy of the tiny dataset's tables with a record that lacks a field, one with a dangling token.
    for (const std::string copy : {"ds_missing", "ds_dangling"}) {
      fs::create_directories(t / copy);
      for (const auto& e : fs::directory_iterator(ds)) {
        if (e.path().filename() == "v1.0-synth") fs::copy(e.path(), t / copy / "v1.0-synth", fs::copy_options::recursive);
        else fs::create_symlink(e.path(), t / copy / e.path().filename());
      }
    }
    {
      auto j = nlohmann::json::parse(read_file(t / "ds_missing/v1.0-synth/sample.json"));
      j[3].erase("timestamp");
      write_file_atomic(t / "ds_missing/v1.0-synth/sample.json", j.dump());
      auto k = nlohmann::json::parse(read_file(t / "ds_dangling/v1.0-synth/sample_data.json"));
      k[5]["ego_pose_token"] = "no-such-pose-token";
      write_file_atomic(t / "ds_dangling/v1.0-synth/sample_data.json", k.dump());
    }
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  static TempDir* dir_;
};
TempDir* BadInput::dir_ = nullptr;

std::vector<Case> catalogue() {
  return {
      // The command line.
      {"unknown subcommand", {"frobnicate"}, 2, {"frobnicate"}},
      {"unknown nested subcommand", {"sweep", "frobnicate", "{T}/spec_no_name.yaml"}, 2, {"frobnicate", "sweep"}},
      {"unknown data subcommand", {"data", "frobnicate"}, 2, {"frobnicate", "data"}},
      {"unknown flag", {"config", "show", "{T}/good.yaml", "--frobnicate"}, 2, {"--frobnicate"}},
      {"unknown top-level flag", {"--frobnicate", "list"}, 2, {"--frobnicate"}},
      {"flag of the wrong type", {"--threads", "abc", "list"}, 2, {"--threads", "abc"}},
      {"negative threads", {"--threads", "-1", "list"}, 2, {"--threads"}},
      {"jobs not a number", {"sweep", "run", "{T}/spec_no_name.yaml", "--jobs", "two"}, 2, {"--jobs", "two"}},
      {"missing required flag", {"data", "ground", "--points", "{T}/good.pcd.bin"}, 2, {"--out"}},
      {"unknown registry", {"list", "nonsense"}, 2, {"nonsense"}},
      // Configs and overrides.
      {"missing config", {"config", "show", "{T}/none.yaml"}, 2, {"none.yaml"}},
      {"folder for a config", {"config", "show", "{T}/a_folder.yaml"}, 2, {"a_folder.yaml"}},
      {"empty config", {"config", "show", "{T}/empty.yaml"}, 2, {"empty.yaml"}},
      {"YAML syntax error", {"config", "show", "{T}/syntax.yaml"}, 2, {"syntax.yaml:3"}},
      {"unknown config key", {"config", "show", "{T}/unknown_key.yaml"}, 2, {"unknown_key.yaml", "train.epochz"}},
      {"config value of the wrong type", {"config", "show", "{T}/wrong_type.yaml"}, 2, {"wrong_type.yaml", "train.epochs"}},
      {"missing base", {"config", "show", "{T}/missing_base.yaml"}, 2, {"nowhere/else.yaml"}},
      {"unknown method", {"config", "show", "{T}/bad_method.yaml"}, 2, {"method", "weakmotion_xx"}},
      {"bad ground key", {"config", "show", "{T}/bad_ground.yaml"}, 2, {"data.ground.distance"}},
      {"override of the wrong type", {"config", "show", "{T}/good.yaml", "train.epochs=abc"}, 2, {"train.epochs", "abc"}},
      {"override of an unknown key", {"config", "show", "{T}/good.yaml", "train.epochz=3"}, 2, {"train.epochz"}},
      {"override without =", {"config", "show", "{T}/good.yaml", "train.epochs"}, 2, {"train.epochs"}},
      // Sweep specs.
      {"missing sweep spec", {"sweep", "plan", "{T}/none.yaml"}, 2, {"none.yaml"}},
      {"sweep spec with an unknown key", {"sweep", "plan", "{T}/spec_unknown_key.yaml"}, 2, {"spec_unknown_key.yaml", "sedes"}},
      {"sweep axis over an unknown key", {"sweep", "plan", "{T}/spec_bad_axis.yaml"}, 2, {"spec_bad_axis.yaml", "train.epochz"}},
      {"sweep axes not a list", {"sweep", "plan", "{T}/spec_axes_map.yaml"}, 2, {"spec_axes_map.yaml", "axes"}},
      {"sweep seeds not a list", {"sweep", "plan", "{T}/spec_seeds.yaml"}, 2, {"spec_seeds.yaml", "seeds"}},
      {"sweep spec with a missing base", {"sweep", "run", "{T}/spec_missing_base.yaml"}, 2, {"nowhere.yaml"}},
      {"empty sweep spec", {"sweep", "status", "{T}/empty.yaml"}, 2, {"empty.yaml"}},
      // Results databases and reports.
      {"report of a sweep that does not exist", {"report", "--sweep", "nope"}, 2, {"motionlab.sqlite", "nope"}},
      {"report without a database", {"report", "--db", "{T}/none.sqlite"}, 2, {"none.sqlite"}},
      {"report of a newer schema", {"report", "--db", "{T}/newer.sqlite"}, 2, {"newer.sqlite", "schema"}},
      {"report of a file that is not SQLite", {"report", "--db", "{T}/garbage.sqlite"}, 2, {"garbage.sqlite"}},
      {"report in an unknown format", {"report", "--sweep", "recorded", "--format", "pdf"}, 2, {"--format", "pdf"}},
      {"compare of unknown versions", {"report", "--sweep", "recorded", "--compare", "aaa..bbb"}, 2, {"aaa"}},
      {"sweep status on a newer schema", {"sweep", "status", "{T}/spec_ok.yaml", "--db", "{T}/newer.sqlite"}, 2,
       {"newer.sqlite", "schema"}},
      {"sweep run on a file that is not SQLite", {"sweep", "run", "{T}/spec_ok.yaml", "--db", "{T}/garbage.sqlite"}, 2,
       {"garbage.sqlite"}},
      // Point files and label arrays.
      {"empty sweep file", {"data", "ground", "--points", "{T}/empty.pcd.bin", "--out", "{T}/m.npy"}, 2, {"empty.pcd.bin"}},
      {"point file cut inside a point", {"data", "ground", "--points", "{T}/cut.pcd.bin", "--out", "{T}/m.npy"}, 2,
       {"cut.pcd.bin", "28 bytes"}},
      {"NaN inside a point file", {"data", "ground", "--points", "{T}/nan.pcd.bin", "--out", "{T}/m.npy"}, 2,
       {"nan.pcd.bin", "point 7"}},
      {"Inf inside a point file", {"data", "ground", "--points", "{T}/inf.pcd.bin", "--out", "{T}/m.npy"}, 2,
       {"inf.pcd.bin", "point 9"}},
      {"folder for a point file", {"data", "ground", "--points", "{T}/a_folder.yaml", "--out", "{T}/m.npy"}, 2, {"a_folder.yaml"}},
      {"unknown ground method", {"data", "ground", "--points", "{T}/good.pcd.bin", "--out", "{T}/m.npy", "--method", "magic"}, 2,
       {"--method", "magic"}},
      {"labels of another length",
       {"data", "ground", "--points", "{T}/good.pcd.bin", "--out", "{T}/m.npy", "--metrics", "{T}/labels_short.npy"}, 2,
       {"labels_short.npy", "150", "200"}},
      {"labels of another dtype",
       {"data", "ground", "--points", "{T}/good.pcd.bin", "--out", "{T}/m.npy", "--metrics", "{T}/labels_f32.npy"}, 2,
       {"labels_f32.npy", "float32"}},
      {"labels cut short", {"data", "ground", "--points", "{T}/good.pcd.bin", "--out", "{T}/m.npy", "--metrics", "{T}/labels_cut.npy"},
       2, {"labels_cut.npy"}},
      {"labels that are not .npy",
       {"data", "ground", "--points", "{T}/good.pcd.bin", "--out", "{T}/m.npy", "--metrics", "{T}/labels_text.npy"}, 2,
       {"labels_text.npy"}},
      // Evaluation and loss inputs.
      {"NaN in a prediction", {"eval", "metrics", "--inputs", "{T}/eval_nan", "--out", "{T}/m.json"}, 2,
       {"eval_pred_disp_0p5s.npy", "NaN"}},
      {"evaluation input cut short", {"eval", "metrics", "--inputs", "{T}/eval_cut", "--out", "{T}/m.json"}, 2, {"eval_gt_disp.npy"}},
      {"evaluation inputs missing", {"eval", "metrics", "--inputs", "{T}/none", "--out", "{T}/m.json"}, 2, {"none"}},
      {"evaluation of a folder that is no run", {"eval", "{T}/eval_nan"}, 2, {"eval_nan"}},
      {"loss input of the wrong shape", {"loss", "eval", "--loss", "rccd", "--inputs", "{T}/loss_in", "--out", "{T}/r.json"}, 2,
       {"disp_pred.npy", "expected (2, H, W)"}},
      {"unknown loss preset", {"loss", "eval", "--loss", "l3", "--inputs", "{T}/loss_in", "--out", "{T}/r.json"}, 2, {"l3"}},
      // Checkpoints.
      {"reference checkpoint cut short", {"model", "import", "--from", "{T}/cut.pth", "--model", "weakmotionnet", "--out", "{T}/x.ckpt"},
       2, {"cut.pth"}},
      {"checkpoint of another model",
       {"model", "run", "--model", "presegnet", "--weights", "{T}/wm.ckpt", "--input", "{T}/bev_inf.npy", "--out", "{T}/o"}, 2,
       {"wm.ckpt", "weakmotionnet"}},
      {"motionlab checkpoint cut short",
       {"model", "run", "--model", "weakmotionnet", "--weights", "{T}/wm_cut.ckpt", "--input", "{T}/bev_inf.npy", "--out", "{T}/o"}, 2,
       {"wm_cut.ckpt"}},
      {"Inf in a BEV input",
       {"model", "run", "--model", "weakmotionnet", "--weights", "{T}/wm.ckpt", "--input", "{T}/bev_inf.npy", "--out", "{T}/o"}, 2,
       {"bev_inf.npy", "Inf"}},
      {"unknown model", {"model", "summary", "--model", "motionnett"}, 2, {"motionnett"}},
      // Datasets and caches.
      {"missing dataset", {"data", "check", "--dataset", "{T}/none"}, 2, {"none"}},
      {"table record without a field", {"data", "check", "--dataset", "{T}/ds_missing"}, 2, {"sample.json", "timestamp"}},
      {"dangling token", {"data", "check", "--dataset", "{T}/ds_dangling"}, 2, {"sample_data.json", "no-such-pose-token"}},
      {"prepare from a table without a field", {"data", "prepare", "--config", "{T}/good.yaml", "--dataset", "{T}/ds_missing", "--out", "{T}/c"},
       2, {"sample.json", "timestamp"}},
      {"unknown synthetic profile", {"data", "synth", "--out", "{T}/new_ds", "--profile", "huge"}, 2, {"huge"}},
      {"synth into a non-empty folder", {"data", "synth", "--out", "{T}/loss_in", "--profile", "tiny"}, 2, {"loss_in"}},
      {"train from a missing cache", {"train", "{T}/good.yaml", "--cache", "{T}/no_cache"}, 2, {"no_cache"}},
      {"train with a bad override", {"train", "{T}/good.yaml", "train.lr=fast"}, 2, {"train.lr", "fast"}},
  };
}

std::string substitute(std::string s, const fs::path& t) {
  for (const auto& [key, value] : {std::pair<std::string, std::string>{"{T}", t.string()}, {"{D}", synth_fixture().string()}}) {
    for (auto pos = s.find(key); pos != std::string::npos; pos = s.find(key, pos + value.size())) s.replace(pos, key.size(), value);
  }
  return s;
}

}  // namespace

TEST_F(BadInput, EveryCaseIsOneLineNamingTheFileAndFieldAndLeavesNothingBehind) {
  const auto cases = catalogue();
  EXPECT_GE(cases.size(), 40u);
  std::printf("%zu bad-input cases\n", cases.size());
  const fs::path t = dir_->path();
  for (const auto& c : cases) {
    std::vector<std::string> args;
    for (const auto& a : c.args) args.push_back(substitute(a, t));
    const auto before = snapshot(t);
    const auto r = run_motionlab(args, t);
    const auto after = snapshot(t);
    SCOPED_TRACE(c.name + ": motionlab " + join(args, " "));
    EXPECT_EQ(r.exit_code, c.code) << r.err;
    EXPECT_EQ(describe_changes(before, after), "") << "the failing command touched the sandbox";
    const auto lines = r.err_lines();
    EXPECT_EQ(lines.size(), 1u) << r.err;
    if (lines.size() != 1) continue;
    EXPECT_EQ(lines[0].rfind("error: ", 0), 0u) << lines[0];
    for (const auto& m : c.must) EXPECT_NE(lines[0].find(substitute(m, t)), std::string::npos) << "missing '" << m << "' in: " << lines[0];
  }
}
