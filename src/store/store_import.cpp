// Importing a finished run folder into the store: its metrics (test, val and the derived columns), curves,
// figure, provenance and the code version the result is kept under.
#include <sqlite3.h>

#include <cmath>
#include <fstream>
#include <string>

#include "core/error.hpp"
#include "core/fs.hpp"
#include "store/stmt.hpp"
#include "store/store.hpp"

namespace fs = std::filesystem;
using nlohmann::json;

namespace motionlab::store {

using namespace detail;

// Each run's error sums and cell counts per scene of a split (metrics.json "scene_sums"): what a bootstrap
// over the split's scenes draws for a claim's runs together (report/scene_noise.hpp). Created on first use,
// not by a migration, as `claims` (store.hpp, kSchemaVersion).
const char* const kSceneSumsTable = R"(
CREATE TABLE IF NOT EXISTS scene_sums (run_id TEXT NOT NULL, version TEXT NOT NULL, split TEXT NOT NULL, scene INTEGER NOT NULL,
  sum_static REAL, sum_slow REAL, sum_fast REAL, sum_static_far REAL,
  n_static REAL, n_slow REAL, n_fast REAL, n_static_far REAL, PRIMARY KEY (run_id, version, split, scene)))";

std::string Store::import_run(const std::string& run_id, const fs::path& dir, bool current) {
  const json metrics = json::parse(read_file(dir / "metrics.json"));
  json status = json::object();
  if (fs::exists(dir / "status.json")) status = json::parse(read_file(dir / "status.json"));
  std::vector<json> curves;
  if (fs::exists(dir / "train.jsonl")) {
    std::ifstream in(dir / "train.jsonl");
    std::string line;
    while (std::getline(in, line))
      if (!line.empty()) curves.push_back(json::parse(line));
  }
  std::string figure;
  if (fs::exists(dir / "bev_figure.json")) figure = read_file(dir / "bev_figure.json");
  const json prov = status.value("provenance", json::object());
  const std::string version = result_version(prov);
  std::string precision;
  int threads = 0;
  if (fs::exists(dir / "config.json")) {
    const json cfg = json::parse(read_file(dir / "config.json"));
    const json full = cfg.value("full", json::object());
    precision = full.value("train", json::object()).value("precision", "");
    const json rt = full.value("runtime", json::object());
    if (rt.contains("threads") && rt["threads"].is_number_integer()) threads = rt["threads"].get<int>();
  }
  transaction([&] {
    exec(kSceneSumsTable);
    Stmt(db_, "DELETE FROM metrics WHERE run_id = ?1 AND version = ?2").bind(1, run_id).bind(2, version).step();
    Stmt(db_, "DELETE FROM scene_sums WHERE run_id = ?1 AND version = ?2").bind(1, run_id).bind(2, version).step();
    // The figure and curves of the run's newest result are named as they are ("bev", "loss"); those of a
    // result moved aside carry its version ("bev@<version>", "loss@<version>"), for the sweeps that read it.
    const std::string at = current ? std::string() : "@" + version;
    if (current) {
      Stmt(db_, "DELETE FROM figures WHERE run_id = ?1 AND name = 'bev'").bind(1, run_id).step();
      Stmt(db_, "DELETE FROM curves WHERE run_id = ?1 AND instr(name, '@') = 0").bind(1, run_id).step();
    } else {
      Stmt(db_, "DELETE FROM figures WHERE run_id = ?1 AND name = ?2").bind(1, run_id).bind(2, "bev" + at).step();
      Stmt(db_, "DELETE FROM curves WHERE run_id = ?1 AND substr(name, -length(?2)) = ?2").bind(1, run_id).bind(2, at).step();
    }
    if (!figure.empty())
      Stmt(db_, "INSERT INTO figures(run_id, name, data_json) VALUES (?1, ?2, ?3)").bind(1, run_id).bind(2, "bev" + at).bind(3, figure).step();
    auto put = [&](const std::string& split, const json& m) {
      auto one = [&](const std::string& name, double v) {
        Stmt(db_, "INSERT INTO metrics(run_id, version, split, name, value) VALUES (?1, ?5, ?2, ?3, ?4)")
            .bind(1, run_id).bind(2, split).bind(3, name).bind(4, v).bind(5, version).step();
      };
      for (const char* g : {"static", "slow", "fast", "static_far"}) {
        if (!m.contains(g)) continue;  // static_far: metrics from before it
        one(std::string(g) + ".mean", m[g]["mean"].get<double>());
        one(std::string(g) + ".median", m[g]["median"].get<double>());
        one(std::string(g) + ".count", m[g]["count"].get<double>());
      }
      // The evaluation's own noise (a bootstrap over the split's scenes): "eval_noise.slow", ...
      if (m.contains("eval_noise") && m["eval_noise"].is_object())
        for (const char* g : {"static", "slow", "fast", "static_far", "scenes"})
          if (m["eval_noise"].contains(g) && m["eval_noise"][g].is_number())
            one(std::string("eval_noise.") + g, m["eval_noise"][g].get<double>());
      if (m.contains("scene_sums") && m["scene_sums"].is_object() && m["scene_sums"].contains("scenes"))
        for (const auto& row : m["scene_sums"]["scenes"]) {
          if (!row.is_array() || row.size() != 9) continue;
          Stmt ins(db_, "INSERT OR REPLACE INTO scene_sums VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12)");
          ins.bind(1, run_id).bind(2, version).bind(3, split).bind(4, int(row[0].get<std::int64_t>()));
          for (int k = 1; k < 9; ++k) ins.bind(4 + k, row[std::size_t(k)].get<double>());
          ins.step();
        }
      for (const char* a : {"bg_acc", "fg_acc", "overall_acc"})
        if (m.contains(a)) one(a, m[a].get<double>());
      // PreSegNet's own accuracy on the validation split (Table 8), beside the run's metrics of its split.
      if (m.contains("training") && m["training"].contains("presegnet") && m["training"]["presegnet"].contains("val"))
        for (const auto& [a, v] : m["training"]["presegnet"]["val"].items())
          if (v.is_number()) one("presegnet." + a, v.get<double>());
      // The same cells scored for a prediction of no motion (the floor of a table: report.calibration).
      if (m.contains("zero_motion") && m["zero_motion"].is_object())
        for (const auto& [g, v] : m["zero_motion"].items())
          if (v.is_number()) one("zero_motion." + g, v.get<double>());
      // The diagnostics beside the protocol (eval/metrics.hpp): "oracle_fgbg.static", "no_zeroing.fast", ...
      if (m.contains("diagnostics")) {
        for (const auto& [mode, groups] : m["diagnostics"].items())
          for (const auto& [g, v] : groups.items()) one(mode + "." + g, v.get<double>());
      }
      // The static mean split into background-category and object-category cells (eval/metrics.hpp).
      if (m.contains("static_sources")) {
        for (const char* k : {"bg", "fg", "bg_near_moving"}) {
          if (!m["static_sources"].contains(k)) continue;  // bg_near_moving: metrics from before it
          const auto& src = m["static_sources"][k];
          one(std::string("static_") + k, src.value("share_of_static_mean", 0.0));
          one(std::string("static_") + k + ".moved", src.value("moved_fraction", 0.0));
        }
      }
    };
    put(metrics.value("split", "test"), metrics);
    if (metrics.contains("val")) put("val", metrics["val"]);
    for (const auto& c : curves) {
      auto one = [&](const std::string& name, double v) {
        Stmt(db_, "INSERT OR REPLACE INTO curves(run_id, stage, epoch, name, value) VALUES (?1, ?2, ?3, ?4, ?5)")
            .bind(1, run_id).bind(2, c.value("stage", "")).bind(3, c.value("epoch", 0)).bind(4, name + at).bind(5, v).step();
      };
      one("loss", c.value("loss", 0.0));
      if (c.contains("terms"))
        for (const auto& [k, v] : c["terms"].items()) one(k, v.get<double>());
    }
    if (current)
      Stmt(db_, "UPDATE runs SET state = 'done', reason = '', lease_owner = '', finished = COALESCE(finished, ?2), "
              "train_seconds = ?3, git_sha = ?4, git_dirty = ?5, libtorch = ?6, host = ?7, provenance_json = ?8, "
              "dataset_hash = ?9, version = ?10 WHERE run_id = ?1")
        .bind(1, run_id).bind(2, now_seconds()).bind(3, metrics.value("train_seconds", 0.0))
        .bind(4, prov.value("git_sha", "")).bind(5, prov.value("git_dirty", false) ? 1 : 0)
        .bind(6, prov.value("libtorch", "")).bind(7, prov.value("host", "")).bind(8, prov.dump())
        .bind(9, metrics.value("data_hash", "")).bind(10, version).step();
    Stmt(db_, "INSERT OR REPLACE INTO results(run_id, version, finished, train_seconds, git_sha, git_dirty, diff_sha256, "
              "libtorch, precision, host, dataset_hash, provenance_json, threads) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)")
        .bind(1, run_id).bind(2, version).bind(3, now_seconds()).bind(4, metrics.value("train_seconds", 0.0))
        .bind(5, prov.value("git_sha", "")).bind(6, prov.value("git_dirty", false) ? 1 : 0)
        .bind(7, prov.value("git_diff_sha256", "")).bind(8, prov.value("libtorch", "")).bind(9, precision)
        .bind(10, prov.value("host", "")).bind(11, metrics.value("data_hash", "")).bind(12, prov.dump()).bind(13, threads).step();
  });
  refresh_results_view();
  return version;
}

bool Store::has_result(const std::string& run_id, const std::string& version) {
  Stmt s(db_, "SELECT 1 FROM results WHERE run_id = ?1 AND version = ?2");
  s.bind(1, run_id).bind(2, version);
  return s.step();
}

std::string result_version(const json& provenance) {
  const std::string v = provenance.value("code_version", "");
  if (!v.empty()) return v;
  const std::string sha = provenance.value("git_sha", "");
  if (sha.empty() || sha == "unknown") return "unrecorded";
  return sha.substr(0, 12) + (provenance.value("git_dirty", false) ? "+dirty" : "");
}

}  // namespace motionlab::store
