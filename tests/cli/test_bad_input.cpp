// The bad-input catalogue: every way a user (or a crashed job, or a full disk) hands motionlab a wrong
// command, file or value. Each case runs the real executable in one shared sandbox (its working folder, so
// default outputs like results/ and report/ would land there) and must
//   - exit 2 (bad input) or 1 (a runtime failure), never crash or hang,
//   - print exactly one line on stderr, "error: ...", naming the file and the field (or flag, or key),
//   - leave the sandbox exactly as it was: no file or folder created (no empty results database, no empty
//     report folder), none changed or removed (earlier results untouched).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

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
    else if (!it->is_directory() && !it->is_regular_file()) out[rel] = "special";  // the FIFOs of the hostile cases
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
    d.write("bad_penalty.yaml", "base: " + tiny + "\nloss:\n  penalty: {name: geman_mcclur}\n");
    d.write("bad_model.yaml", "base: " + tiny + "\nmodel: {name: weakmotionet}\n");
    fs::create_directories(t / "a_folder.yaml");
    // Waymo segments: the real fixture with one data byte flipped, and cut inside its record.
    std::string seg = read_file(test_data_dir() / "real/mmdet3d-waymo/waymo_format/validation/val.tfrecord");
    d.write("cut.tfrecord", seg.substr(0, 4000));
    seg[500] ^= 0x20;
    d.write("bad_crc.tfrecord", seg);
    // Sweep specs.
    const std::string spec_base = "base: " + (t / "good.yaml").string() + "\n";
    d.write("spec_unknown_key.yaml", "name: s\n" + spec_base + "seeds: [0]\nsedes: [1]\n");
    d.write("spec_bad_axis.yaml", "name: s\n" + spec_base + "axes:\n  - grid: {train.epochz: [1, 2]}\n");
    d.write("spec_bad_penalty.yaml", "name: s\n" + spec_base + "axes:\n  - grid: {loss.penalty.name: [l1, welsh_leclerc]}\n");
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
    // ---- Hostile input (issue 38): names that would become paths or shell lines, duplicates, limits,
    // files that are no regular files, crashes of damaged formats.
    const std::string good_base = "base: " + (t / "good.yaml").string() + "\n";
    d.write("spec_name_newline.yaml", "name: \"a\\ntouch INJECTED\"\n" + good_base);
    d.write("spec_name_dotdot.yaml", "name: ../../escaped\n" + good_base);
    d.write("spec_name_slash.yaml", "name: a/b\n" + good_base);
    d.write("spec_name_hidden.yaml", "name: .hidden\n" + good_base);
    d.write("spec_name_map.yaml", "name: {a: 1}\n" + good_base);
    d.write("bad stem.yaml", good_base);
    d.write("spec_taken_a.yaml", "name: taken\n" + good_base);
    d.write("spec_taken_b.yaml", "name: taken\n" + good_base);
    {
      store::Store db(t / "results/motionlab.sqlite");
      db.upsert_sweep("taken", nlohmann::json{{"name", "taken"}, {"file", (t / "spec_taken_a.yaml").string()}});
    }
    fs::remove(t / "results/motionlab.sqlite-wal");
    fs::remove(t / "results/motionlab.sqlite-shm");
    d.write("spec_seed_2e32.yaml", "name: s\n" + good_base + "seeds: [4294967296, 1]\n");
    d.write("spec_seed_twice.yaml", "name: s\n" + good_base + "seeds: [0, 1, 0]\n");
    d.write("spec_key_twice.yaml", "name: s\n" + good_base + "seeds: [0]\nseeds: [1]\n");
    d.write("spec_axis_twice.yaml", "name: s\n" + good_base +
                                        "axes:\n  - grid: {train.epochs: [1, 2]}\n  - grid: {train.epochs: [1, 2]}\n");
    d.write("spec_two_docs.yaml", "name: s\n" + good_base + "---\nname: t\n");
    d.write("two_docs.yaml", "base: " + tiny + "\n---\ntrain: {epochs: 3}\n");
    d.write("hex_float.yaml", "base: " + tiny + "\ntrain: {lr: 0x1p-10}\n");
    d.write("seed_2e32.yaml", "base: " + tiny + "\nseed: 4294967296\n");
    {
      for (int i = 0; i < 2000; ++i) d.write("chain/c" + std::to_string(i) + ".yaml", i + 1 < 2000 ? "base: c" + std::to_string(i + 1) + ".yaml\n" : "seed: 1\n");
    }
    {  // 9 levels of 10 aliases: 10^9 nodes when expanded
      std::string bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n";
      for (int i = 1; i < 9; ++i) {
        bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
        for (int k = 0; k < 10; ++k) bomb += (k ? ", *a" : "*a") + std::to_string(i - 1);
        bomb += "]\n";
      }
      d.write("alias_bomb.yaml", "base: " + tiny + "\n" + bomb);
      d.write("spec_alias_bomb.yaml", "name: s\n" + good_base + "report:\n  notes:\n" + [&] {
        std::string indented;
        for (const auto& line : split(bomb, '\n'))
          if (!line.empty()) indented += "    " + line + "\n";
        return indented;
      }());
    }
    {
      std::string grid = "name: s\n" + good_base + "axes:\n  - grid:\n";
      for (int k = 0; k < 10; ++k) {
        grid += "      k" + std::to_string(k) + ": [";
        for (int v = 0; v < 100; ++v) grid += (v ? ", " : "") + std::to_string(v);
        grid += "]\n";
      }
      d.write("spec_huge_grid.yaml", grid);
      std::string many = "name: s\n" + good_base + "seeds: [";
      for (int v = 0; v < 1001; ++v) many += (v ? ", " : "") + std::to_string(v);
      d.write("spec_many_seeds.yaml", many + "]\n");
      std::string million = "name: s\n" + good_base + "seeds: [";
      for (int v = 0; v < 1000000; ++v) million += (v ? "," : "") + std::to_string(v);
      d.write("spec_million_seeds.yaml", million + "]\n");
      std::string deep = "base: " + tiny + "\nnotes: ";
      for (int k = 0; k < 100; ++k) deep += "[";
      for (int k = 0; k < 100; ++k) deep += "]";
      d.write("deep.yaml", deep + "\n");
    }
    {
      std::string nb = std::string("base: ") + tiny + "\ntrain: {epochs: 3}\n";
      nb.insert(nb.size() - 2, 1, '\0');
      d.write("nul_byte.yaml", nb);
    }
    d.write("nul_key.yaml", "base: " + tiny + "\n\"tra\\0in\": {epochs: 3}\n");
    if (::mkfifo((t / "fifo.yaml").c_str(), 0644) != 0 || ::mkfifo((t / "fifo.pcd.bin").c_str(), 0644) != 0) std::abort();
    d.write("fifo_base.yaml", "base: fifo.yaml\n");
    d.write("devzero_base.yaml", "base: /dev/zero\n");
    {  // a sparse .npy whose header claims 1 TiB of uint8 (the file is that large, its blocks are not)
      std::string head = serialize_npy(NpyArray::zeros(DType::kUInt8, {0}));
      const std::string shape = "(1099511627776,)";
      const auto at = head.find("(0,)");
      head.replace(at, 4, shape);
      head.resize(head.size() - (shape.size() - 4));  // keep the header length: trim padding
      head.back() = '\n';
      d.write("sparse.npy", head);
      if (::truncate((t / "sparse.npy").c_str(), (off_t(1) << 40) + off_t(head.size())) != 0) std::abort();
    }
    {  // a stored zip whose one entry's local-header offset (zip64) is 2^64 - 16: "negative"
      std::string z;
      auto u16 = [&](std::uint16_t v) { z.append(reinterpret_cast<const char*>(&v), 2); };
      auto u32 = [&](std::uint32_t v) { z.append(reinterpret_cast<const char*>(&v), 4); };
      auto u64 = [&](std::uint64_t v) { z.append(reinterpret_cast<const char*>(&v), 8); };
      const std::string name = "archive/data.pkl";
      const std::size_t cd = z.size();
      u32(0x02014b50), u16(45), u16(45), u16(0), u16(0), u16(0), u16(0), u32(0), u32(4), u32(4);
      u16(std::uint16_t(name.size())), u16(12), u16(0), u16(0), u16(0), u32(0), u32(0xFFFFFFFFu);
      z += name;
      u16(0x0001), u16(8), u64(std::uint64_t(0) - 16);
      const std::size_t cd_size = z.size() - cd;
      u32(0x06054b50), u16(0), u16(0), u16(1), u16(1), u32(std::uint32_t(cd_size)), u32(std::uint32_t(cd)), u16(0);
      d.write("negative_offset.pth", z);
    }
    {  // a store whose schema version is negative
      store::create_database_at_schema(t / "negative.sqlite", store::kSchemaVersion);
      std::fstream f(t / "negative.sqlite", std::ios::in | std::ios::out | std::ios::binary);
      f.seekp(60);
      const char v[4] = {char(0xFF), char(0xFF), char(0xFF), char(0xFB)};  // -5
      f.write(v, 4);
    }
    fs::create_directories(t / "out_folder");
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
      // Names from the torch-free catalogues, refused before any training with the closest name.
      {"misspelled penalty", {"config", "show", "{T}/bad_penalty.yaml"}, 2,
       {"bad_penalty.yaml:3", "loss.penalty.name", "did you mean 'geman_mcclure'?"}},
      {"misspelled model", {"config", "show", "{T}/bad_model.yaml"}, 2, {"bad_model.yaml:2", "model.name", "did you mean 'weakmotionnet'?"}},
      {"override of the wrong type", {"config", "show", "{T}/good.yaml", "train.epochs=abc"}, 2, {"train.epochs", "abc"}},
      {"override of an unknown key", {"config", "show", "{T}/good.yaml", "train.epochz=3"}, 2, {"train.epochz"}},
      {"override without =", {"config", "show", "{T}/good.yaml", "train.epochs"}, 2, {"train.epochs"}},
      // Sweep specs.
      {"missing sweep spec", {"sweep", "plan", "{T}/none.yaml"}, 2, {"none.yaml"}},
      {"sweep spec with an unknown key", {"sweep", "plan", "{T}/spec_unknown_key.yaml"}, 2, {"spec_unknown_key.yaml", "sedes"}},
      {"sweep axis over an unknown key", {"sweep", "plan", "{T}/spec_bad_axis.yaml"}, 2, {"spec_bad_axis.yaml", "train.epochz"}},
      {"sweep axis over a misspelled penalty", {"sweep", "plan", "{T}/spec_bad_penalty.yaml"}, 2,
       {"loss.penalty.name", "did you mean 'welsch_leclerc'?"}},
      {"sweep axes not a list", {"sweep", "plan", "{T}/spec_axes_map.yaml"}, 2, {"spec_axes_map.yaml", "axes"}},
      {"sweep seeds not a list", {"sweep", "plan", "{T}/spec_seeds.yaml"}, 2, {"spec_seeds.yaml", "seeds"}},
      {"sweep spec with a missing base", {"sweep", "run", "{T}/spec_missing_base.yaml"}, 2, {"nowhere.yaml"}},
      {"empty sweep spec", {"sweep", "status", "{T}/empty.yaml"}, 2, {"empty.yaml"}},
      // Results databases and reports.
      {"report of a sweep that does not exist", {"report", "--sweep", "nope"}, 2, {"motionlab.sqlite", "nope"}},
      {"report without a database", {"report", "--db", "{T}/none.sqlite"}, 2, {"none.sqlite"}},
      {"results export without a database", {"results", "export", "--db", "{T}/none.sqlite"}, 2, {"none.sqlite", "no results database"}},
      {"results export of an unknown format", {"results", "export", "--format", "xml"}, 2, {"--format", "xml"}},
      {"results export of claims on one split", {"results", "export", "--claims", "--split", "val"}, 2, {"--split", "--claims"}},
      {"results export of the claims of an unknown sweep", {"results", "export", "--claims", "--sweep", "nope"}, 2, {"no sweep 'nope'", "recorded"}},
      {"report of a newer schema", {"report", "--db", "{T}/newer.sqlite"}, 2, {"newer.sqlite", "schema"}},
      {"report of a file that is not SQLite", {"report", "--db", "{T}/garbage.sqlite"}, 2, {"garbage.sqlite"}},
      {"report in an unknown format", {"report", "--sweep", "recorded", "--format", "pdf"}, 2, {"--format", "pdf"}},
      {"compare of unknown versions", {"report", "--sweep", "recorded", "--compare", "aaa..bbb"}, 2, {"aaa"}},
      {"sweep status on a newer schema", {"sweep", "status", "{T}/spec_ok.yaml", "--db", "{T}/newer.sqlite"}, 2,
       {"newer.sqlite", "schema"}},
      {"sweep run on a file that is not SQLite", {"sweep", "run", "{T}/spec_ok.yaml", "--db", "{T}/garbage.sqlite"}, 2,
       {"garbage.sqlite"}},
      // Waymo segments.
      {"Waymo segment with a bad CRC", {"data", "waymo", "{T}/bad_crc.tfrecord"}, 2,
       {"bad_crc.tfrecord: record 0 (byte 0): data CRC mismatch (stored 0x21D6D483"}},
      {"Waymo segment cut inside a record", {"data", "waymo", "{T}/cut.tfrecord"}, 2, {"cut.tfrecord: record 0", "truncated record"}},
      {"missing Waymo segment", {"data", "waymo", "{T}/none.tfrecord"}, 2, {"none.tfrecord"}},
      {"folder for a Waymo segment", {"data", "waymo", "{T}/a_folder.yaml"}, 2, {"a_folder.yaml"}},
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
      // Hostile input (issue 38). Names that become paths or shell words.
      {"sweep name with a line break", {"sweep", "plan", "{T}/spec_name_newline.yaml"}, 2, {"spec_name_newline.yaml:1", "name", "\\n"}},
      {"sweep name with ../ (submit)", {"sweep", "submit", "{T}/spec_name_dotdot.yaml", "--dry-run", "--out", "{T}/slurm"}, 2,
       {"spec_name_dotdot.yaml", "name", "'/'"}},
      {"sweep name with a slash (run)", {"sweep", "run", "{T}/spec_name_slash.yaml"}, 2, {"spec_name_slash.yaml", "name"}},
      {"sweep name of a hidden file", {"sweep", "plan", "{T}/spec_name_hidden.yaml"}, 2, {"spec_name_hidden.yaml", "start with a letter"}},
      {"sweep name that is a mapping", {"sweep", "plan", "{T}/spec_name_map.yaml"}, 2, {"spec_name_map.yaml", "name"}},
      {"sweep named by an invalid file stem", {"sweep", "plan", "{T}/bad stem.yaml"}, 2, {"bad stem.yaml", "set name:"}},
      {"report of a sweep name with ../", {"report", "--sweep", "../x"}, 2, {"--sweep", "../x"}},
      {"synthetic dataset version with ../", {"data", "synth", "--out", "{T}/new_ds", "--profile", "tiny", "--version", "../v"}, 2,
       {"--version", "../v"}},
      {"SLURM partition with a line break",
       {"sweep", "submit", "{T}/spec_ok.yaml", "--dry-run", "--out", "{T}/slurm", "--partition", "gpu\ntouch INJECTED"}, 2,
       {"--partition", "control character"}},
      {"extra #SBATCH line with a line break",
       {"sweep", "submit", "{T}/spec_ok.yaml", "--dry-run", "--out", "{T}/slurm", "--sbatch-arg", "--qos=x\nrm -rf ~"}, 2,
       {"--sbatch-arg"}},
      // Silent data loss or corruption.
      {"a second spec file under a recorded sweep's name", {"sweep", "plan", "{T}/spec_taken_b.yaml"}, 2,
       {"spec_taken_b.yaml", "spec_taken_a.yaml", "taken", "--take-over-name"}},
      {"a seed of 2^32", {"sweep", "plan", "{T}/spec_seed_2e32.yaml"}, 2, {"spec_seed_2e32.yaml:3", "seeds", "4294967296"}},
      {"a config seed of 2^32", {"config", "show", "{T}/seed_2e32.yaml"}, 2, {"seed_2e32.yaml:2", "seed"}},
      {"a seed listed twice", {"sweep", "plan", "{T}/spec_seed_twice.yaml"}, 2, {"spec_seed_twice.yaml", "listed twice"}},
      // Silently accepted mistakes.
      {"a repeated top-level key in a spec", {"sweep", "plan", "{T}/spec_key_twice.yaml"}, 2, {"spec_key_twice.yaml:4", "seeds", "duplicate key"}},
      {"a repeated axis", {"sweep", "plan", "{T}/spec_axis_twice.yaml"}, 2, {"spec_axis_twice.yaml", "same run"}},
      {"a second YAML document in a spec", {"sweep", "plan", "{T}/spec_two_docs.yaml"}, 2, {"spec_two_docs.yaml", "second YAML document"}},
      {"a second YAML document in a config", {"config", "show", "{T}/two_docs.yaml"}, 2, {"two_docs.yaml", "second YAML document"}},
      {"a hexadecimal float", {"config", "show", "{T}/hex_float.yaml"}, 2, {"hex_float.yaml:2", "train.lr", "0x1p-10"}},
      {"a hexadecimal float override", {"config", "show", "{T}/good.yaml", "train.lr=0x1p-10"}, 2, {"train.lr", "0x1p-10"}},
      {"ground distance NaN", {"data", "ground", "--points", "{T}/good.pcd.bin", "--out", "{T}/m.npy", "--distance", "nan"}, 2,
       {"--distance", "data.ground.distance"}},
      {"ground candidate height Inf",
       {"data", "ground", "--points", "{T}/good.pcd.bin", "--out", "{T}/m.npy", "--candidate-max-z", "inf"}, 2, {"--candidate-max-z"}},
      {"ground iterations out of the key's range",
       {"data", "ground", "--points", "{T}/good.pcd.bin", "--out", "{T}/m.npy", "--iterations", "0"}, 2, {"--iterations"}},
      // Crashes.
      {"a 2,000-deep base chain", {"config", "show", "{T}/chain/c0.yaml"}, 2, {"base", "deeper than 32"}},
      {"a checkpoint zip entry at a negative offset",
       {"model", "import", "--from", "{T}/negative_offset.pth", "--model", "weakmotionnet", "--out", "{T}/x.ckpt"}, 2,
       {"negative_offset.pth"}},
      {"a store of a negative schema version", {"report", "--db", "{T}/negative.sqlite"}, 2, {"negative.sqlite", "schema version -5"}},
      {"ground with 100,000 threads", {"data", "ground", "--points", "{T}/good.pcd.bin", "--out", "{T}/m.npy", "--threads", "100000"}, 2,
       {"--threads", "100000"}},
      // Hangs and unbounded memory.
      {"a YAML alias bomb in a config", {"config", "show", "{T}/alias_bomb.yaml"}, 2, {"alias_bomb.yaml", "alias"}},
      {"a YAML alias bomb in a spec", {"sweep", "plan", "{T}/spec_alias_bomb.yaml"}, 2, {"spec_alias_bomb.yaml", "alias"}},
      {"a grid of 10 axes x 100 values", {"sweep", "plan", "{T}/spec_huge_grid.yaml"}, 2, {"spec_huge_grid.yaml", "1e+20 jobs"}},
      {"1,001 seeds", {"sweep", "plan", "{T}/spec_many_seeds.yaml"}, 2, {"spec_many_seeds.yaml", "1001 seeds"}},
      {"a million seeds (a spec over the size limit)", {"sweep", "plan", "{T}/spec_million_seeds.yaml"}, 2,
       {"spec_million_seeds.yaml", "MiB"}},
      {"YAML nested 100 deep", {"config", "show", "{T}/deep.yaml"}, 2, {"deep.yaml"}},
      {"a FIFO as a config base", {"config", "show", "{T}/fifo_base.yaml"}, 2, {"fifo.yaml", "FIFO"}},
      {"a FIFO as a config", {"config", "show", "{T}/fifo.yaml"}, 2, {"fifo.yaml", "FIFO"}},
      {"a FIFO as a point file", {"data", "ground", "--points", "{T}/fifo.pcd.bin", "--out", "{T}/m.npy"}, 2, {"fifo.pcd.bin", "FIFO"}},
      {"/dev/zero as a config base", {"config", "show", "{T}/devzero_base.yaml"}, 2, {"/dev/zero", "character device"}},
      {"/dev/zero as a point file", {"data", "ground", "--points", "/dev/zero", "--out", "{T}/m.npy", "--fields", "5"}, 2,
       {"/dev/zero", "character device"}},
      {"a sparse .npy claiming 1 TiB",
       {"data", "ground", "--points", "{T}/good.pcd.bin", "--out", "{T}/m.npy", "--metrics", "{T}/sparse.npy"}, 2,
       {"sparse.npy", "larger than"}},
      // Messages.
      {"a NUL byte in YAML", {"config", "show", "{T}/nul_byte.yaml"}, 2, {"nul_byte.yaml:2", "NUL byte"}},
      {"a NUL escape in a key", {"config", "show", "{T}/nul_key.yaml"}, 2, {"nul_key.yaml", "NUL"}},
      {"a path argument that is no UTF-8", {"config", "show", "{T}/\xff\xfe.yaml"}, 2, {"argument 3", "UTF-8"}},
      {"100,000 threads per job", {"sweep", "run", "{T}/spec_ok.yaml", "--db", "{T}/fresh/motionlab.sqlite", "--threads-per-job", "100000"},
       2, {"--threads-per-job"}},
      {"loss eval with a folder for --out", {"loss", "eval", "--loss", "rccd", "--inputs", "{T}/loss_in", "--out", "{T}/out_folder"}, 2,
       {"--out", "out_folder", "directory"}},
      {"eval metrics with a folder for --out", {"eval", "metrics", "--inputs", "{T}/eval_nan", "--out", "{T}/out_folder"}, 2,
       {"--out", "out_folder"}},
      {"plan of a missing spec creates no store", {"sweep", "plan", "{T}/none.yaml", "--db", "{T}/fresh/motionlab.sqlite"}, 2, {"none.yaml"}},
      {"plan of a spec with a missing base creates no store",
       {"sweep", "plan", "{T}/spec_missing_base.yaml", "--db", "{T}/fresh/motionlab.sqlite"}, 2, {"nowhere.yaml"}},
      {"status of a hostile spec creates no store", {"sweep", "status", "{T}/spec_name_slash.yaml", "--db", "{T}/fresh/motionlab.sqlite"},
       2, {"name"}},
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
  EXPECT_GE(cases.size(), 110u);  // 67 before the hostile-input cases of issue 38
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
