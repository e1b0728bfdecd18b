// Config system: base chains, merge, overrides, strict typing, canonical form and run ids.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "config/experiment.hpp"
#include "config/reindex.hpp"
#include "core/fs.hpp"
#include "core/profiles.hpp"
#include "data/bev_grid.hpp"
#include "config/loss_options.hpp"
#include "support/testing.hpp"

using namespace motionlab;
using namespace motionlab::config;
using motionlab::test::TempDir;

namespace {

std::filesystem::path chain(const std::string& name) { return test::test_data_dir() / "config/chain" / name; }

std::string error_of(const std::filesystem::path& file, const std::vector<std::string>& overrides = {}) {
  try {
    resolve_experiment(file, overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "<no error>";
}

}  // namespace

TEST(ConfigChain, MergesBasesInOrderThenTheFile) {
  const auto r = resolve_experiment(chain("exp.yaml"), {});
  const auto& c = r.config;
  EXPECT_EQ(c.method, "selfmotion_ng");  // from common.yaml, two levels down
  EXPECT_EQ(c.profile, "cpu");           // cpu.yaml
  EXPECT_EQ(c.train.epochs, 12);         // cpu.yaml overrides common.yaml
  EXPECT_EQ(c.train.batch_size, 8);      // common.yaml survives the merge
  EXPECT_DOUBLE_EQ(c.train.lr, 0.001);   // exp.yaml
  EXPECT_EQ(c.seed, 3);
  EXPECT_DOUBLE_EQ(c.model.width, 0.5);
  EXPECT_EQ(c.data.x_range[0], -16.0);
  EXPECT_DOUBLE_EQ(c.data.annotation_ratio, 0.01);
  // loss: !replace drops common.yaml's phi: it returns to the default.
  EXPECT_EQ(c.loss.preset, "rccd");
  EXPECT_DOUBLE_EQ(c.loss.schedule.static_weight, LossConfig{}.schedule.static_weight);
  // Defaults fill whatever no file sets.
  EXPECT_EQ(c.data.num_frames, 5);
  EXPECT_EQ(c.train.milestones, (std::vector<int>{10, 20, 30, 40}));
}

TEST(ConfigChain, OverridesParseToTheFieldType) {
  const auto r = resolve_experiment(chain("exp.yaml"),
                                    {"train.epochs=7", "train.milestones=[2, 4]", "data.legacy_close_removal=true",
                                     "model.name=presegnet", "runtime.threads=2"});
  EXPECT_EQ(r.config.train.epochs, 7);
  EXPECT_EQ(r.config.train.milestones, (std::vector<int>{2, 4}));
  EXPECT_TRUE(r.config.data.legacy_close_removal);
  EXPECT_EQ(r.config.model.name, "presegnet");
  EXPECT_EQ(r.config.runtime.threads, 2);
}

TEST(ConfigIds, StableAndSensitiveToTheRightKeys) {
  const auto a = resolve_experiment(chain("exp.yaml"), {"train.epochs=5"});
  const auto b = resolve_experiment(chain("exp.yaml"), {"train.epochs=5"});
  EXPECT_EQ(a.run_id, b.run_id);
  EXPECT_EQ(a.run_id.size(), 64u);
  EXPECT_EQ(a.group_id.size(), 64u);

  const auto seed = resolve_experiment(chain("exp.yaml"), {"train.epochs=5", "seed=4"});
  EXPECT_NE(seed.run_id, a.run_id);
  EXPECT_EQ(seed.group_id, a.group_id);

  const auto runtime = resolve_experiment(chain("exp.yaml"), {"train.epochs=5", "runtime.threads=1"});
  EXPECT_EQ(runtime.run_id, a.run_id);
  EXPECT_EQ(runtime.group_id, a.group_id);
  EXPECT_FALSE(runtime.canonical.contains("runtime"));

  const auto lr = resolve_experiment(chain("exp.yaml"), {"train.epochs=5", "train.lr=0.002"});
  EXPECT_NE(lr.run_id, a.run_id);
  EXPECT_NE(lr.group_id, a.group_id);
}

TEST(ConfigIds, IndependentOfSpellingAndKeyOrder) {
  TempDir d;
  d.write("a.yaml", "seed: 1\ntrain:\n  lr: 0.001\n  epochs: 3\nmethod: raw_points\n");
  d.write("b.yaml", "method: raw_points\ntrain: {epochs: 3, lr: 1e-3}\nseed: 1\nmodel: {width: 1}\n");
  EXPECT_EQ(resolve_experiment(d / "a.yaml", {}).run_id, resolve_experiment(d / "b.yaml", {}).run_id);
}

TEST(ConfigIds, CanonicalYamlReadsBackToTheSameId) {
  const auto a = resolve_experiment(chain("exp.yaml"), {"seed=9"});
  TempDir d;
  d.write("canon.yaml", to_yaml(a.full));
  const auto b = resolve_experiment(d / "canon.yaml", {});
  EXPECT_EQ(a.run_id, b.run_id);
  EXPECT_EQ(a.full, b.full);
}

TEST(ConfigIds, KeysAddedLaterKeepTheRunIdsOfEarlierResults) {
  // The recorded results (sweeps/cpu/methods.yaml, table1.yaml, ...: WeakMotion-FB (100 %), cpu profile,
  // seed 0) keep their run id when keys are added: a key added later is left out of the canonical form
  // at its old behaviour. They were trained on the first cpu world from zero motion, which the specs pin.
  const auto exp = std::filesystem::path(MOTIONLAB_SOURCE_DIR) / "experiments/cpu/weakmotion_fb.yaml";
  const std::string world = "data.dataset=results/data/synth-cpu", paper_start = "loss.penalty_warmup_epochs=0";
  const auto fp32 = resolve_experiment(exp, {world, paper_start, "data.annotation_ratio=1.0"});
  EXPECT_EQ(fp32.run_id, "90c0b6473370883a64b026dc09f7614fb74292d164ee4bdfe99b585cbd08a4b2");
  EXPECT_FALSE(fp32.canonical["train"].contains("precision"));
  EXPECT_EQ(fp32.full["train"]["precision"], "fp32");
  const auto bf16 = resolve_experiment(exp, {world, paper_start, "data.annotation_ratio=1.0", "train.precision=bf16"});
  EXPECT_EQ(bf16.canonical["train"]["precision"], "bf16");
  EXPECT_NE(bf16.run_id, fp32.run_id);
  EXPECT_NE(bf16.group_id, fp32.group_id);
  EXPECT_EQ(resolve_experiment(exp, {world, paper_start, "data.annotation_ratio=1.0", "train.precision=fp32"}).run_id, fp32.run_id);
  // The L1 start of the penalty: off is the behaviour of every recorded result; on (2 epochs) is the cpu
  // profile's recipe since issue 42, a new run id.
  EXPECT_FALSE(fp32.canonical["loss"].contains("penalty_warmup_epochs"));
  EXPECT_EQ(fp32.full["loss"]["penalty_warmup_epochs"], 0);
  const auto warm = resolve_experiment(exp, {world, "data.annotation_ratio=1.0", "loss.penalty_warmup_epochs=2"});
  EXPECT_NE(warm.run_id, fp32.run_id);
  EXPECT_EQ(warm.config.loss.options().penalty_warmup_epochs, 2);
  const auto recipe = resolve_experiment(exp, {world, "data.annotation_ratio=1.0"});
  EXPECT_EQ(recipe.full["loss"]["penalty_warmup_epochs"], 2);
  EXPECT_EQ(recipe.run_id, warm.run_id);
}

TEST(ConfigLoss, ThePresetSuppliesTheOptionsAndExplicitKeysOverrideThem) {
  const auto exp = std::filesystem::path(MOTIONLAB_SOURCE_DIR) / "experiments/cpu/weakmotion_fb.yaml";
  const auto l2 = resolve_experiment(exp, {"loss.preset=chamfer_l2"});
  EXPECT_EQ(l2.config.loss.shape.penalty.name, "l2");
  EXPECT_FALSE(l2.config.loss.shape.past_term);
  EXPECT_FALSE(l2.config.loss.shape.reweight);
  EXPECT_EQ(l2.config.loss.shape.smooth_weight, 0.0);
  EXPECT_EQ(l2.full["loss"]["past_term"], false);  // config.yaml shows the resolved options
  const auto l2_past = resolve_experiment(exp, {"loss.preset=chamfer_l2", "loss.past_term=true", "loss.theta2=2"});
  EXPECT_TRUE(l2_past.config.loss.shape.past_term);
  EXPECT_EQ(l2_past.config.loss.shape.theta2, 2.0);
  EXPECT_EQ(l2_past.config.loss.shape.penalty.name, "l2");  // the rest stays the preset's
  // The trainer's options: the shape with phi and the warmup of the config.
  const auto o = l2_past.config.loss.options();
  EXPECT_EQ(o.static_weight, l2_past.config.loss.schedule.static_weight);
  EXPECT_EQ(o.conf_warmup_epochs, l2_past.config.loss.schedule.conf_warmup_epochs);
  EXPECT_TRUE(o.past_term);
  // A key set in the file wins over the preset named by an override, too.
  TempDir d;
  d.write("e.yaml", "base: " + exp.string() + "\nloss: {smooth_k: 4}\n");
  const auto k4 = resolve_experiment(d / "e.yaml", {"loss.preset=chamfer_gm"});
  EXPECT_EQ(k4.config.loss.shape.smooth_k, 4);
  EXPECT_EQ(k4.config.loss.shape.penalty.name, "geman_mcclure");
  // Bad values of the new keys are refused like any other key; an unknown preset names the valid ones.
  EXPECT_NE(error_of(exp, {"loss.smooth_k=0"}).find("loss.smooth_k: expected an integer in [1, 64]"), std::string::npos);
  EXPECT_NE(error_of(exp, {"loss.combination=sum"}).find("loss.combination: expected one of paper, cvpr_ccd"), std::string::npos);
  EXPECT_NE(error_of(exp, {"loss.preset=rccd_smooht"}).find("did you mean 'rccd_smooth'"), std::string::npos);
  EXPECT_NE(error_of(exp, {"loss.penalty.nmae=l1"}).find("loss.penalty.nmae: unknown key (did you mean 'loss.penalty.name'?)"),
            std::string::npos);
}

TEST(ConfigLoss, TwoSpellingsOfOneLossAreOneRun) {
  const auto exp = std::filesystem::path(MOTIONLAB_SOURCE_DIR) / "experiments/cpu/weakmotion_fb.yaml";
  auto id = [&](std::vector<std::string> o) { return resolve_experiment(exp, o).run_id; };
  // A preset spelled by its options is the preset.
  EXPECT_EQ(id({"loss.preset=multiframe_gm"}), id({"loss.preset=chamfer_gm", "loss.past_term=true"}));
  EXPECT_EQ(id({"loss.preset=rccd_smooth"}), id({"loss.preset=rccd", "loss.smooth_weight=1.0"}));
  EXPECT_EQ(id({"loss.preset=chamfer_l2"}),
            id({"loss.penalty.name=l2", "loss.past_term=false", "loss.reweight=false", "loss.smooth_weight=0"}));
  EXPECT_EQ(id({"loss.preset=ccd_l1"}), id({"loss.preset=ccd_cvpr", "loss.combination=paper"}));
  // Setting a key to the preset's own value changes nothing.
  EXPECT_EQ(id({}), id({"loss.theta2=0.5", "loss.penalty.scale=1"}));
  const auto m = resolve_experiment(exp, {"loss.preset=chamfer_gm", "loss.past_term=true"});
  EXPECT_EQ(m.canonical["loss"]["preset"], "multiframe_gm");
  EXPECT_FALSE(m.canonical["loss"].contains("past_term"));
  // Every preset is its own run.
  std::set<std::string> ids;
  for (const auto& p : loss::loss_presets().names()) ids.insert(id({"loss.preset=" + p}));
  EXPECT_EQ(ids.size(), loss::loss_presets().names().size());
}

TEST(ConfigLoss, ALossThatIsNoPresetIsHashedByItsOptions) {
  const auto exp = std::filesystem::path(MOTIONLAB_SOURCE_DIR) / "experiments/cpu/weakmotion_fb.yaml";
  const auto cauchy = resolve_experiment(exp, {"loss.penalty.name=barron", "loss.penalty.alpha=0"});
  EXPECT_FALSE(cauchy.canonical["loss"].contains("preset"));
  EXPECT_EQ(cauchy.canonical["loss"]["options"]["penalty"]["name"], "barron");
  EXPECT_EQ(cauchy.canonical["loss"]["options"]["penalty"]["alpha"], 0.0);
  EXPECT_EQ(cauchy.full["loss"]["preset"], "rccd_smooth");  // the spelling stays in config.yaml
  // The same options from another preset are the same run; other options are another run.
  EXPECT_EQ(cauchy.run_id,
            resolve_experiment(exp, {"loss.preset=rccd", "loss.smooth_weight=1", "loss.penalty.name=barron",
                                     "loss.penalty.alpha=0"}).run_id);
  EXPECT_NE(cauchy.run_id, resolve_experiment(exp, {"loss.penalty.name=barron", "loss.penalty.alpha=1"}).run_id);
  EXPECT_NE(cauchy.run_id, resolve_experiment(exp, {}).run_id);
  // config.yaml of such a run reads back to the same run.
  TempDir d;
  d.write("canon.yaml", to_yaml(cauchy.full));
  EXPECT_EQ(resolve_experiment(d / "canon.yaml", {}).run_id, cauchy.run_id);
}

TEST(ConfigIds, KeysAMethodNeverReadsAreNotPartOfItsRunId) {
  // The PreSegNet schedule names a different WeakMotion-FB experiment, but not a different SelfMotion-NG,
  // WeakMotion-NG or raw-points one.
  const auto exp = std::filesystem::path(MOTIONLAB_SOURCE_DIR) / "experiments/cpu/weakmotion_fb.yaml";
  for (const char* method : {"selfmotion_ng", "weakmotion_ng", "raw_points"}) {
    const std::string m = std::string("method=") + method;
    const std::string model = std::string("model.name=") + (std::string(method) == "selfmotion_ng" ? "selfmotionnet" : "weakmotionnet");
    const auto a = resolve_experiment(exp, {m, model});
    const auto b = resolve_experiment(exp, {m, model, "train.stage1_epochs=3", "train.stage1_samples_per_epoch=0",
                                            "train.stage1_batch_size=2", "train.presegnet_bn_train_mode=true"});
    EXPECT_EQ(a.run_id, b.run_id) << method;
    EXPECT_EQ(b.full["train"]["stage1_epochs"], 3) << method;  // still in the full form (config.yaml)
    EXPECT_FALSE(b.canonical["train"].contains("stage1_epochs")) << method;
    EXPECT_EQ(b.unread.size(), 4u) << method;
    EXPECT_NE(a.run_id, resolve_experiment(exp, {m, model, "train.lr=0.002"}).run_id) << method;
  }
  for (const char* method : {"weakmotion_fb", "weakmotion_cvpr"}) {
    const std::string m = std::string("method=") + method;
    const auto a = resolve_experiment(exp, {m});
    EXPECT_NE(a.run_id, resolve_experiment(exp, {m, "train.stage1_epochs=3"}).run_id) << method;
    EXPECT_TRUE(a.unread.empty()) << method;
  }
}

namespace {

// A run folder named `name` holding the config.yaml of `exp` (trained on data `hash`), as training writes it.
void fake_run(const TempDir& d, const std::string& name, const ResolvedExperiment& exp, const std::string& hash) {
  const std::string dir = "runs/" + name + "/";
  d.write(dir + "config.yaml", to_yaml(exp.full));
  d.write(dir + "config.json", nlohmann::json{{"run_id", name}, {"group_id", "g"}, {"canonical", {{"old", 1}}}}.dump());
  d.write(dir + "status.json", nlohmann::json{{"state", "done"}, {"data_hash", hash}}.dump());
  d.write(dir + "metrics.json", nlohmann::json{{"run_id", name}, {"static", {{"mean", 0.5}}}}.dump());
  d.write(dir + "checkpoints/final.pt", "weights");
}

}  // namespace

TEST(Reindex, MovesRunsToTheirCurrentIdsAndKeepsWhatItCannotPlace) {
  TempDir d;
  const auto exp = std::filesystem::path(MOTIONLAB_SOURCE_DIR) / "experiments/cpu/selfmotion_ng.yaml";
  const auto self = resolve_experiment(exp, {"train.stage1_epochs=10"});
  const auto other = resolve_experiment(exp, {"seed=1"});
  const auto fb = resolve_experiment(std::filesystem::path(MOTIONLAB_SOURCE_DIR) / "experiments/cpu/weakmotion_fb.yaml", {});
  const std::string old_a(64, 'a'), old_b(64, 'b'), old_c(64, 'c');
  fake_run(d, old_a, self, "H");       // recorded under an older canonical form: moves
  fake_run(d, old_b, self, "H");       // the same experiment a second time: its id is taken, kept
  fake_run(d, old_c, other, "OTHER");  // trained on other data: kept
  fake_run(d, fb.run_id, fb, "H");     // already at its id
  d.write("runs/notes.txt", "x");
  const auto hash = [](const ResolvedExperiment&) { return std::string("H"); };

  const auto dry = reindex_runs(d / "runs", true, hash);
  EXPECT_EQ(dry.moved, 1);
  EXPECT_EQ(dry.skipped, 2);
  EXPECT_EQ(dry.unchanged, 1);
  EXPECT_TRUE(std::filesystem::exists(d / ("runs/" + old_a)));  // a dry run renames nothing
  EXPECT_FALSE(std::filesystem::exists(d / ("runs/" + self.run_id)));

  const auto r = reindex_runs(d / "runs", false, hash);
  EXPECT_EQ(r.moved, 1);
  EXPECT_EQ(r.skipped, 2);
  EXPECT_EQ(r.unchanged, 1);
  const auto moved = d / ("runs/" + self.run_id);
  EXPECT_FALSE(std::filesystem::exists(d / ("runs/" + old_a)));
  EXPECT_EQ(read_file(moved / "checkpoints/final.pt"), "weights");
  const auto cfg = nlohmann::json::parse(read_file(moved / "config.json"));
  EXPECT_EQ(cfg["run_id"], self.run_id);
  EXPECT_EQ(cfg["group_id"], self.group_id);
  EXPECT_EQ(cfg["canonical"], self.canonical);
  const auto metrics = nlohmann::json::parse(read_file(moved / "metrics.json"));
  EXPECT_EQ(metrics["run_id"], self.run_id);
  EXPECT_EQ(metrics["static"]["mean"], 0.5);
  EXPECT_TRUE(std::filesystem::exists(d / ("runs/" + old_b + "/checkpoints/final.pt")));
  EXPECT_TRUE(std::filesystem::exists(d / ("runs/" + old_c + "/checkpoints/final.pt")));
  bool said_other_data = false;
  for (const auto& m : r.moves) said_other_data |= m.from == old_c && m.skipped.find("other data") != std::string::npos;
  EXPECT_TRUE(said_other_data);

  // Again: nothing left to move.
  const auto again = reindex_runs(d / "runs", false, hash);
  EXPECT_EQ(again.moved, 0);
  EXPECT_EQ(again.unchanged, 2);
  EXPECT_NE(test::input_error_of([&] { reindex_runs(d / "missing", false, hash); }).find("missing"), std::string::npos);
}

TEST(Reindex, LeavesAFolderInUseWhereItIs) {
  TempDir d;
  const auto self = resolve_experiment(std::filesystem::path(MOTIONLAB_SOURCE_DIR) / "experiments/cpu/selfmotion_ng.yaml", {});
  const std::string old_id(64, 'd');
  fake_run(d, old_id, self, "H");
  const auto hash = [](const ResolvedExperiment&) { return std::string("H"); };
  {
    auto lock = FolderLock::try_acquire(d / ("runs/" + old_id));
    ASSERT_TRUE(lock.has_value());
    const auto r = reindex_runs(d / "runs", false, hash);
    EXPECT_EQ(r.moved, 0);
    ASSERT_EQ(r.moves.size(), 1u);
    EXPECT_NE(r.moves[0].skipped.find("in use"), std::string::npos) << r.moves[0].skipped;
    EXPECT_TRUE(std::filesystem::exists(d / ("runs/" + old_id)));
  }
  EXPECT_EQ(reindex_runs(d / "runs", false, hash).moved, 1);  // released: it moves
  EXPECT_TRUE(std::filesystem::exists(d / ("runs/" + self.run_id + "/metrics.json")));
}

TEST(ConfigErrors, NameFileLineAndKey) {
  TempDir d;
  d.write("x.yaml", "method: raw_points\ntrain:\n  epochs: 3\n  epoch: 4\n");
  const std::string e = error_of(d / "x.yaml");
  EXPECT_NE(e.find((d / "x.yaml").string() + ":4: train.epoch: unknown key (did you mean 'train.epochs'?)"),
            std::string::npos)
      << e;
}

TEST(ConfigErrors, TypesAndRanges) {
  TempDir d;
  d.write("int.yaml", "train:\n  epochs: 3.5\n");
  EXPECT_NE(error_of(d / "int.yaml").find("train.epochs: expected an integer in [1, 10000], got '3.5'"),
            std::string::npos)
      << error_of(d / "int.yaml");
  d.write("str.yaml", "train:\n  lr: \"0.1\"\n");
  EXPECT_NE(error_of(d / "str.yaml").find("train.lr: expected"), std::string::npos);
  d.write("bool.yaml", "data:\n  legacy_close_removal: 1\n");
  EXPECT_NE(error_of(d / "bool.yaml").find("data.legacy_close_removal: expected true or false"), std::string::npos);
  d.write("len.yaml", "data:\n  voxel_size: [0.25, 0.25]\n");
  EXPECT_NE(error_of(d / "len.yaml").find("data.voxel_size: expected a list of 3 values"), std::string::npos);
  d.write("elem.yaml", "data:\n  voxel_size: [0.25, 0, 0.4]\n");
  EXPECT_NE(error_of(d / "elem.yaml").find("data.voxel_size[1]: expected a number in (0, 10]"), std::string::npos)
      << error_of(d / "elem.yaml");
  d.write("inc.yaml", "data:\n  x_range: [5, -5]\n");
  EXPECT_NE(error_of(d / "inc.yaml").find("data.x_range: expected strictly increasing"), std::string::npos);
  d.write("choice.yaml", "method: weakmotion_fbb\n");
  EXPECT_NE(error_of(d / "choice.yaml").find("did you mean 'weakmotion_fb'?"), std::string::npos);
  d.write("section.yaml", "train: 5\n");
  EXPECT_NE(error_of(d / "section.yaml").find("train: expected a mapping"), std::string::npos);
  d.write("null.yaml", "seed:\n");
  EXPECT_NE(error_of(d / "null.yaml").find("seed: expected"), std::string::npos);
  d.write("big.yaml", "seed: 99999999999999999999999\n");
  EXPECT_NE(error_of(d / "big.yaml").find("seed: expected"), std::string::npos);
  d.write("nan.yaml", "train:\n  lr: .nan\n");
  EXPECT_NE(error_of(d / "nan.yaml").find("train.lr: expected"), std::string::npos);
}

TEST(ConfigErrors, OverrideProblemsNameTheOverride) {
  const auto f = chain("exp.yaml");
  EXPECT_NE(error_of(f, {"train.epochs"}).find("override 'train.epochs': bad override syntax"), std::string::npos);
  EXPECT_NE(error_of(f, {"train..epochs=3"}).find("bad override syntax"), std::string::npos);
  EXPECT_NE(error_of(f, {"=3"}).find("bad override syntax"), std::string::npos);
  EXPECT_NE(error_of(f, {"train.epoch=3"}).find("train.epoch: unknown key (did you mean 'train.epochs'?)"),
            std::string::npos);
  EXPECT_NE(error_of(f, {"train.epochs.x=3"}).find("'train.epochs' is a scalar"), std::string::npos);
  EXPECT_NE(error_of(f, {"train.epochs=[1, 2"}).find("YAML syntax error"), std::string::npos);
  EXPECT_NE(error_of(f, {"base=other.yaml"}).find("cannot be overridden"), std::string::npos);
  EXPECT_NE(error_of(f, {"train.epochs=abc"}).find(f.string() + ": override 'train.epochs=abc': train.epochs:"),
            std::string::npos)
      << error_of(f, {"train.epochs=abc"});
}

TEST(ConfigErrors, BaseChainProblems) {
  TempDir d;
  d.write("a.yaml", "base: b.yaml\nseed: 1\n");
  d.write("b.yaml", "base: c.yaml\n");
  d.write("c.yaml", "base: a.yaml\n");
  const std::string cyc = error_of(d / "a.yaml");
  EXPECT_NE(cyc.find((d / "c.yaml").string() + ":1: base: inheritance cycle a.yaml -> b.yaml -> c.yaml -> a.yaml"),
            std::string::npos)
      << cyc;
  d.write("m.yaml", "base: [missing.yaml]\n");
  EXPECT_NE(error_of(d / "m.yaml").find("m.yaml:1: base: no such file 'missing.yaml'"), std::string::npos);
  d.write("t.yaml", "base: {a: 1}\n");
  EXPECT_NE(error_of(d / "t.yaml").find("base: expected a file path"), std::string::npos);
  // A diamond (one base reached twice) is not a cycle.
  d.write("top.yaml", "base: [l.yaml, r.yaml]\n");
  d.write("l.yaml", "base: root.yaml\ntrain: {epochs: 2}\n");
  d.write("r.yaml", "base: root.yaml\n");
  d.write("root.yaml", "seed: 5\n");
  EXPECT_EQ(resolve_experiment(d / "top.yaml", {}).config.seed, 5);
}

TEST(ConfigErrors, FileLevelProblems) {
  TempDir d;
  d.write("empty.yaml", "\n  \n");
  EXPECT_NE(error_of(d / "empty.yaml").find("empty config file"), std::string::npos);
  d.write("list.yaml", "- a\n- b\n");
  EXPECT_NE(error_of(d / "list.yaml").find("expected a mapping of keys at the top level"), std::string::npos);
  d.write("dup.yaml", "train:\n  epochs: 3\n  epochs: 4\n");
  EXPECT_NE(error_of(d / "dup.yaml").find("dup.yaml:3: train.epochs: duplicate key (first defined at line 2)"),
            std::string::npos)
      << error_of(d / "dup.yaml");
  d.write("utf.yaml", "seed: 1\nmethod: \"\xff\"\n");
  EXPECT_NE(error_of(d / "utf.yaml").find("utf.yaml:2: invalid UTF-8"), std::string::npos) << error_of(d / "utf.yaml");
  // Found by fuzz_config_yaml: valid UTF-8 text whose YAML escape "\_" yaml-cpp turns into a lone byte 0xA0
  // escaped as a JSON type error when the config was hashed.
  d.write("esc.yaml", "seed: 1\ndata:\n  dataset: \"a\\_b\"\n");
  EXPECT_NE(error_of(d / "esc.yaml").find("esc.yaml:3: data.dataset: the value is no valid UTF-8 after its YAML escapes"),
            std::string::npos)
      << error_of(d / "esc.yaml");
  d.write("syn.yaml", "train: [1, 2\n");
  EXPECT_NE(error_of(d / "syn.yaml").find("YAML syntax error"), std::string::npos);
  d.write("tag.yaml", "train: !merge {epochs: 2}\n");
  EXPECT_NE(error_of(d / "tag.yaml").find("unknown tag '!merge'"), std::string::npos);
  std::filesystem::create_directories(d / "dir.yaml");
  EXPECT_NE(error_of(d / "dir.yaml").find("is a directory"), std::string::npos);
  EXPECT_NE(error_of(d / "none.yaml").find("no such file"), std::string::npos);
}

TEST(ConfigKeys, ListsEveryLeafWithRuntimeFlag) {
  const auto keys = list_keys<ExperimentConfig>();
  bool saw_threads = false, saw_epochs = false;
  for (const auto& k : keys) {
    if (k.key == "runtime.threads") saw_threads = k.runtime;
    if (k.key == "train.epochs") saw_epochs = !k.runtime && k.default_json == "80";
  }
  EXPECT_TRUE(saw_threads);
  EXPECT_TRUE(saw_epochs);
}

TEST(Profiles, RegistryAgreesWithTheProfileConfigs) {
  for (const std::string name : {"paper", "cpu", "tiny"}) {
    const auto r = resolve_experiment(std::filesystem::path(MOTIONLAB_SOURCE_DIR) / "experiments/profiles" /
                                          (name + ".yaml"),
                                      {});
    const Profile& p = profiles().get(name);
    const auto& d = r.config.data;
    EXPECT_EQ(r.config.profile, name);
    data::BevGrid g;
    g.x_range = d.x_range;
    g.y_range = d.y_range;
    g.z_range = d.z_range;
    g.voxel = d.voxel_size;
    EXPECT_EQ(g.size_x(), p.grid) << name;
    EXPECT_EQ(g.size_y(), p.grid) << name;
    EXPECT_EQ(g.size_z(), p.height_bins) << name;
    EXPECT_DOUBLE_EQ(r.config.model.width, p.width) << name;
  }
}
