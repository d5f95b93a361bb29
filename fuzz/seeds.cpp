#include "fuzz/seeds.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "fuzz/targets.h"
#include "support/parquet_test_writer.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/data/dataset_wire.h"
#include "trajcat/data/robomimic_hdf5.h"

namespace trajcat::fuzz {
namespace {

namespace fs = std::filesystem;

std::string join(const std::vector<std::string>& parts) {
  std::string out;
  for (size_t i = 0; i < parts.size(); ++i) out += (i ? kSeparator : "") + parts[i];
  return out;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string first_lines(const std::string& path, int n) {
  std::ifstream in(path);
  std::string out, line;
  for (int i = 0; i < n && std::getline(in, line); ++i) out += line + "\n";
  return out;
}

data::Dataset tiny_dataset() {
  data::Dataset ds;
  ds.format = "robomimic-hdf5";
  ds.source = "seed";
  for (int i = 0; i < 2; ++i) {
    data::Episode e;
    e.actions = data::Array2f(6, 3, 0.5f * static_cast<float>(i));
    e.observations["eef_pos"] = data::Array2f(6, 2, 1.0f);
    e.fs = 20.0;
    e.action_kinds = {data::ActionKind::kDelta, data::ActionKind::kAbsolute,
                      data::ActionKind::kGripper};
    e.action_names = {"dx", "y", "grip"};
    e.task = "lift the cube";
    e.source = "seed";
    e.index = i;
    ds.episodes.push_back(e);
  }
  return ds;
}

std::string bytes_of(const std::vector<uint8_t>& v) { return std::string(v.begin(), v.end()); }

std::vector<std::string> parquet_seeds(const std::string& shared) {
  using namespace trajcat::testing;
  std::vector<std::string> out;
  const std::vector<TestColumn> columns = {
      float_list_column("action", {0.1, 0.2, 0.3, 0.4, 0.5, 0.6}, 2),
      int64_column("episode_index", {0, 0, 0}), int64_column("frame_index", {0, 1, 2}),
      double_column("timestamp", {0.0, 0.1, 0.2}), string_column("task", {"a", "b", "a"}, true)};
  for (int codec : {0, 1, 2, 6}) {
    TestWriteOptions o;
    o.codec = codec;
    out.push_back(bytes_of(write_test_parquet(columns, 3, o)));
  }
  TestWriteOptions v2;
  v2.data_page_v2 = true;
  v2.rows_per_page = 1;
  out.push_back(bytes_of(write_test_parquet(columns, 3, v2)));
  if (!shared.empty()) {
    const std::string g1 = shared + "/lerobot-g1-pick-bottle/data/chunk-000/episode_000010.parquet";
    if (fs::exists(g1)) out.push_back(slurp(g1));
  }
  return out;
}

std::vector<std::string> lerobot_meta_seeds(const std::string& shared) {
  std::vector<std::string> out;
  out.push_back(join({R"({"codebase_version": "v2.1", "fps": 30, "chunks_size": 1000,
 "data_path": "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet",
 "features": {"action": {"dtype": "float32", "shape": [2], "names": ["x", "y"]}}})",
                      "{\"episode_index\": 0, \"tasks\": [\"t\"], \"length\": 3}\n",
                      "{\"task_index\": 0, \"task\": \"t\"}\n"}));
  if (!shared.empty()) {
    const std::string meta = shared + "/lerobot-g1-pick-bottle/meta/";
    if (fs::exists(meta + "info.json")) {
      out.push_back(join({slurp(meta + "info.json"), first_lines(meta + "episodes.jsonl", 4),
                          first_lines(meta + "tasks.jsonl", 2)}));
    }
  }
  return out;
}

std::vector<std::string> hdf5_seeds(const std::string& shared) {
  std::vector<std::string> out;
  const std::string path = scratch_dir() + "/seed.hdf5";
  data::write_robomimic_hdf5(tiny_dataset(), path);
  out.push_back(slurp(path));
  if (!shared.empty()) {
    const std::string wipe = shared + "/robosuite-demos/wipe/demo.hdf5";  // the smallest
    if (fs::exists(wipe)) out.push_back(slurp(wipe));
  }
  return out;
}

std::vector<std::string> zarr_seeds(const std::string& shared) {
  std::vector<std::string> out;
  std::string raw(6 * 4, '\0');
  for (int i = 0; i < 6; ++i) {
    float v = 0.25f * static_cast<float>(i);
    std::memcpy(&raw[i * 4], &v, 4);
  }
  out.push_back(join({R"({"zarr_format": 2, "shape": [3, 2], "chunks": [3, 2], "dtype": "<f4",
 "compressor": null, "fill_value": 0.0, "filters": null, "order": "C"})",
                      raw}));
  out.push_back(join({R"({"zarr_format": 2, "shape": [4], "chunks": [2], "dtype": "<i8",
 "compressor": null, "fill_value": 0, "filters": null, "order": "C"})",
                      std::string(16, '\1')}));
  if (!shared.empty()) {
    const std::string action = shared + "/pusht-zarr/pusht_cchi_v7_replay.zarr/data/action/";
    if (fs::exists(action + "0.0")) {
      // The PushT action array cut to its first chunk (161 × 2, blosc/zstd).
      out.push_back(join({R"({"chunks": [161, 2], "compressor": {"blocksize": 0, "clevel": 5,
 "cname": "zstd", "id": "blosc", "shuffle": 2}, "dtype": "<f4", "fill_value": 0.0,
 "filters": null, "order": "C", "shape": [161, 2], "zarr_format": 2})",
                          slurp(action + "0.0")}));
    }
  }
  return out;
}

std::vector<std::string> csv_seeds() {
  return {"time,action_0,action_1\n0,1,2\n0.1,1.5,2\n0.2,2,2.5\n",
          "episode,action_0,obs_q\n0,1,0.5\n0,2,0.5\n1,3,1e-3\n1,nan,2\n",
          "timestamp,episode_index,action.0,action.1\n0.0,0,1,2\n0.05,0,1,2\n"};
}

std::vector<std::string> checkpoint_seeds() {
  CheckpointWriter w;
  w.put_json("config", {{"d_model", 32}, {"name", "tiny"}});
  w.put_blob("model", std::string(64, '\x42'));
  CheckpointWriter empty;
  return {w.serialize(), empty.serialize()};
}

}  // namespace

std::vector<std::string> make_seeds(const std::string& target, const std::string& shared) {
  if (target == "parquet") return parquet_seeds(shared);
  if (target == "lerobot_meta") return lerobot_meta_seeds(shared);
  if (target == "hdf5" || target == "hdf5_worker") return hdf5_seeds(shared);
  if (target == "zarr") return zarr_seeds(shared);
  if (target == "csv") return csv_seeds();
  if (target == "checkpoint") return checkpoint_seeds();
  if (target == "dataset_wire") return {data::encode_dataset(tiny_dataset())};
  return {};
}

}  // namespace trajcat::fuzz
