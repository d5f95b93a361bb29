#pragma once
// Internal: LeRobot metadata — meta/info.json, the episode tables (v2.x episodes.jsonl, v3.x
// meta/episodes/chunk-*/file-*.parquet) and the task tables (tasks.jsonl, tasks.parquet).

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace trajcat::data::lerobot {

struct Feature {
  std::string dtype;  ///< "float32", "int64", "video", ...
  std::vector<int64_t> shape;
  std::vector<std::string> names;  ///< flattened names (empty when absent or not a flat list)
};

struct Info {
  std::string path;              ///< meta/info.json
  std::string codebase_version;  ///< "v2.1", "v3.0", ...
  int major_version = 0;         ///< 2 or 3
  double fps = 0.0;
  std::string data_path;   ///< template relative to the dataset root
  std::string video_path;  ///< template of video files ({video_key} and integer variables)
  int64_t chunks_size = 1000;
  std::string robot_type;
  std::map<std::string, Feature> features;
};

struct EpisodeMeta {
  int64_t index = 0;
  int64_t length = 0;
  std::vector<std::string> tasks;
  int64_t data_chunk = 0;   ///< v3: data/chunk_index
  int64_t data_file = 0;    ///< v3: data/file_index
  int64_t from_index = -1;  ///< v3: dataset_from_index (-1 when absent)
  int64_t to_index = -1;    ///< v3: dataset_to_index
  /// v3: per video feature, where the episode lies in which file (videos/<key>/...).
  struct VideoSpan {
    int64_t chunk = 0;
    int64_t file = 0;
    double from_s = 0.0;
    double to_s = -1.0;
  };
  std::map<std::string, VideoSpan> videos;
};

/// Parses <dir>/meta/info.json; throws trajcat::Error naming the file and field.
Info read_info(const std::string& dir);

/// Episodes sorted by index (v2.x: meta/episodes.jsonl; v3.x: meta/episodes/*/*.parquet).
std::vector<EpisodeMeta> read_episodes(const std::string& dir, const Info& info);

/// task_index → task (v2.x: meta/tasks.jsonl; v3.x: meta/tasks.parquet); empty when absent.
std::map<int64_t, std::string> read_tasks(const std::string& dir, const Info& info);

/// Expands a Python-format path template such as "data/chunk-{episode_chunk:03d}/..." with
/// integer variables; `where` names the template in error messages.
std::string expand_path_template(const std::string& pattern,
                                 const std::map<std::string, int64_t>& vars,
                                 const std::string& where);

}  // namespace trajcat::data::lerobot
