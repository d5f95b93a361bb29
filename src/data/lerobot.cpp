#include "trajcat/data/lerobot.h"

#include <filesystem>
#include <mutex>
#include <utility>

#include <fmt/ranges.h>

#include "data/array_rows.h"
#include "data/lerobot_meta.h"
#include "trajcat/core/error.h"
#include "trajcat/core/parallel_jobs.h"
#include "trajcat/data/parquet.h"
#include "trajcat/data/timestamps.h"
#include "trajcat/data/video.h"

namespace fs = std::filesystem;

namespace trajcat::data {
namespace {

using lerobot::EpisodeMeta;
using lerobot::Feature;
using lerobot::Info;

bool is_float_dtype(const std::string& dtype) { return dtype == "float32" || dtype == "float64"; }

int64_t feature_width(const Feature& f) {
  int64_t width = 1;
  for (int64_t s : f.shape) width *= s;
  return width;
}

// The columns of one data file that the episodes need.
struct DataFile {
  std::string path;
  Array2f actions;
  std::map<std::string, Array2f> observations;
  std::vector<int64_t> episode_index, frame_index, task_index, index;
  std::vector<double> timestamp;  ///< the `timestamp` column (seconds), empty when absent
};

// A list<float> column as [rows, width], or a scalar float column as [rows, 1].
Array2f read_float_matrix(const ParquetFile& file, const std::string& name) {
  if (file.column(name).is_list) return file.read_float_list_column(name);
  std::vector<double> v = file.read_double_column(name);
  Array2f out(static_cast<int64_t>(v.size()), 1);
  for (size_t i = 0; i < v.size(); ++i) out.values[i] = static_cast<float>(v[i]);
  return out;
}

class Reader {
 public:
  Reader(const std::string& dir, const LoadOptions& options)
      : dir_(dir), options_(options), info_(lerobot::read_info(dir)) {
    action_key_ = options.action_key.empty() ? "action" : options.action_key;
    if (options.fs != 0.0 && options.fs != info_.fps) {
      fail("'{}': fps is {} Hz but a rate of {} Hz was requested", info_.path, info_.fps,
           options.fs);
    }
    auto action = info_.features.find(action_key_);
    if (action == info_.features.end()) {
      fail("'{}': features has no '{}' (the action key)", info_.path, action_key_);
    }
    if (!is_float_dtype(action->second.dtype) || action->second.shape.size() > 1) {
      fail("'{}': features.{} is {} of shape [{}], expected a 1-D float32/float64 vector",
           info_.path, action_key_, action->second.dtype, fmt::join(action->second.shape, ", "));
    }
    action_dim_ = feature_width(action->second);
    action_names_ = action->second.names;
    if (!action_names_.empty() && static_cast<int64_t>(action_names_.size()) != action_dim_) {
      fail("'{}': features.{}.names has {} names, its shape says {} dimensions", info_.path,
           action_key_, action_names_.size(), action_dim_);
    }
    if (options.load_observations) {
      for (const auto& [key, feature] : info_.features) {
        if (key != action_key_ && key.rfind("observation.", 0) == 0 &&
            is_float_dtype(feature.dtype) && feature.shape.size() <= 1) {
          observation_widths_[key] = feature_width(feature);
        }
        if (feature.dtype == "video" && options.load_images) video_keys_.push_back(key);
      }
    }
  }

  /// Hands every selected episode to `sink`, in index order, on the calling thread while
  /// LoadOptions::threads worker threads decode the data files ahead of it (1: all in order on
  /// the caller). The first error in episode order is the one reported. Returns the format and
  /// source, no episodes.
  Dataset read_each(const EpisodeSink& sink) {
    std::vector<EpisodeMeta> episodes = lerobot::read_episodes(dir_, info_);
    int64_t available = episodes.empty() ? 0 : episodes.back().index + 1;
    options_.episodes.check_within(available, fmt::format("'{}'", dir_));
    const std::vector<FileEpisodes> files = group_by_file(episodes);
    const int threads = job_threads(files.size(), options_.threads);
    run_ordered<std::vector<Episode>>(
        files.size(), threads > 1 ? threads : 0, /*lookahead=*/2 * static_cast<size_t>(threads),
        [&](size_t i) {
          DataFile data = load(files[i].path);
          const bool one_episode = files[i].episodes.size() == 1;
          std::vector<Episode> out;
          for (const EpisodeMeta& meta : files[i].episodes) {
            out.push_back(read_episode(meta, data, /*take=*/one_episode));
          }
          return out;
        },
        [&](size_t, std::vector<Episode>&& file_episodes) {
          for (Episode& ep : file_episodes) sink(std::move(ep));
        });
    Dataset ds;
    ds.format = info_.major_version == 2 ? "lerobot-v2.1" : "lerobot-v3.0";
    ds.source = dir_;
    return ds;
  }

 private:
  std::string data_file_path(const EpisodeMeta& meta) const {
    std::map<std::string, int64_t> vars;
    if (info_.major_version == 2) {
      vars = {{"episode_chunk", meta.index / info_.chunks_size}, {"episode_index", meta.index}};
    } else {
      vars = {{"chunk_index", meta.data_chunk},
              {"file_index", meta.data_file},
              {"episode_index", meta.index}};
    }
    std::string relative = lerobot::expand_path_template(
        info_.data_path, vars, fmt::format("'{}': data_path", info_.path));
    return (fs::path(dir_) / relative).string();
  }

  /// The selected episodes, in order, as runs of consecutive episodes in one data file
  /// (v2.1: one episode per file; v3.0: consecutive episodes share a file).
  struct FileEpisodes {
    std::string path;
    std::vector<EpisodeMeta> episodes;
  };
  std::vector<FileEpisodes> group_by_file(const std::vector<EpisodeMeta>& episodes) const {
    std::vector<FileEpisodes> files;
    for (const EpisodeMeta& meta : episodes) {
      if (!options_.episodes.contains(meta.index)) continue;
      std::string path = data_file_path(meta);
      if (files.empty() || files.back().path != path) files.push_back({std::move(path), {}});
      files.back().episodes.push_back(meta);
    }
    return files;
  }

  DataFile load(const std::string& path) const {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) fail("'{}': missing data file", path);
    DataFile file;
    ParquetFile f = ParquetFile::open(path);
    file.actions = read_float_matrix(f, action_key_);
    if (file.actions.cols != action_dim_ && f.num_rows() > 0) {
      fail("'{}': column '{}' is {} wide, meta/info.json says {}", path, action_key_,
           file.actions.cols, action_dim_);
    }
    for (const auto& [key, width] : observation_widths_) {
      Array2f obs = read_float_matrix(f, key);
      if (obs.cols != width && f.num_rows() > 0) {
        fail("'{}': column '{}' is {} wide, meta/info.json says {}", path, key, obs.cols, width);
      }
      file.observations[key] = std::move(obs);
    }
    file.episode_index = f.read_int64_column("episode_index");
    file.frame_index = f.read_int64_column("frame_index");
    if (f.has_column("task_index")) file.task_index = f.read_int64_column("task_index");
    if (f.has_column("index")) file.index = f.read_int64_column("index");
    if (f.has_column("timestamp")) file.timestamp = f.read_double_column("timestamp");
    file.path = path;
    return file;
  }

  /// `take`: the episode is the file's only one, so its streams may be moved out of `data`.
  Episode read_episode(const EpisodeMeta& meta, DataFile& data, bool take) {
    const int64_t rows = static_cast<int64_t>(data.episode_index.size());
    int64_t begin = 0;
    while (begin < rows && data.episode_index[static_cast<size_t>(begin)] != meta.index) ++begin;
    if (info_.major_version == 2 && begin != 0 && rows > 0) {
      fail("'{}': row 0 has episode_index {}, expected {}", data.path, data.episode_index[0],
           meta.index);
    }
    int64_t end = begin;
    while (end < rows && data.episode_index[static_cast<size_t>(end)] == meta.index) ++end;
    if (info_.major_version == 2 && end != rows) {
      fail("'{}': row {} has episode_index {}, expected {}", data.path, end,
           data.episode_index[static_cast<size_t>(end)], meta.index);
    }
    if (end - begin != meta.length) {
      fail("'{}': episode {} has {} frames, the episode metadata says {}", data.path, meta.index,
           end - begin, meta.length);
    }
    for (int64_t t = 0; t < meta.length; ++t) {
      int64_t frame = data.frame_index[static_cast<size_t>(begin + t)];
      if (frame != t) {
        fail("'{}': episode {} frame {} has frame_index {}, expected {}", data.path, meta.index, t,
             frame, t);
      }
    }
    if (meta.from_index >= 0 && !data.index.empty()) {
      int64_t first = data.index[static_cast<size_t>(begin)];
      if (first != meta.from_index || meta.to_index - meta.from_index != meta.length) {
        fail("'{}': episode {} spans index [{}, {}), the episode metadata says [{}, {})", data.path,
             meta.index, first, first + meta.length, meta.from_index, meta.to_index);
      }
    }

    Episode ep;
    const int64_t end_row = begin + meta.length;
    ep.actions = take ? detail::take_rows(data.actions, begin, end_row)
                      : detail::slice_rows(data.actions, begin, end_row);
    for (auto& [key, obs] : data.observations) {
      ep.observations[key] =
          take ? detail::take_rows(obs, begin, end_row) : detail::slice_rows(obs, begin, end_row);
    }
    ep.fs = info_.fps;
    ep.timestamps = irregular_timestamps(data, begin, meta);
    ep.action_names = action_names_;
    ep.task = task_of(meta, data, begin);
    ep.source = data.path;
    ep.index = meta.index;
    ep.metadata["lerobot_version"] = info_.codebase_version;
    if (!info_.robot_type.empty()) ep.metadata["robot_type"] = info_.robot_type;
    read_videos(meta, data, begin, ep);
    return ep;
  }

  std::string video_file_path(const EpisodeMeta& meta, const std::string& key) const {
    std::string pattern = info_.video_path;
    for (size_t at; (at = pattern.find("{video_key}")) != std::string::npos;) {
      pattern.replace(at, 11, key);
    }
    std::map<std::string, int64_t> vars;
    if (info_.major_version == 2) {
      vars = {{"episode_chunk", meta.index / info_.chunks_size}, {"episode_index", meta.index}};
    } else {
      auto span = meta.videos.find(key);
      vars = {{"chunk_index", span == meta.videos.end() ? 0 : span->second.chunk},
              {"file_index", span == meta.videos.end() ? 0 : span->second.file},
              {"episode_index", meta.index}};
    }
    return (fs::path(dir_) / lerobot::expand_path_template(
                                 pattern, vars, fmt::format("'{}': video_path", info_.path)))
        .string();
  }

  /// Each video feature's frames at the episode's steps (timestamp column, else t / fps; on
  /// the file's clock from the episode's from_timestamp for v3). A missing video file is noted
  /// in metadata skipped_obs (datasets are often shared without their videos).
  void read_videos(const EpisodeMeta& meta, const DataFile& data, int64_t begin, Episode& ep) {
    std::vector<std::string> skipped;
    for (const std::string& key : video_keys_) {
      const std::string path = video_file_path(meta, key);
      std::error_code ec;
      if (!fs::is_regular_file(path, ec)) {
        skipped.push_back(fmt::format("{} (no video file {})", key, path));
        continue;
      }
      auto span = meta.videos.find(key);
      VideoDecodeOptions o;
      o.width = options_.video_width;
      o.height = options_.video_height;
      o.tolerance_s = options_.video_tolerance_s;
      if (span != meta.videos.end()) {
        o.from_s = span->second.from_s;
        o.to_s = span->second.to_s;
      }
      std::vector<double> times(static_cast<size_t>(meta.length));
      for (int64_t t = 0; t < meta.length; ++t) {
        times[static_cast<size_t>(t)] =
            o.from_s + (data.timestamp.empty() ? static_cast<double>(t) / info_.fps
                                               : data.timestamp[static_cast<size_t>(begin + t)]);
      }
      const DecodedVideo video = decode_video(path, o);
      ep.images[key] =
          frames_at(video, times, o.tolerance_s,
                    fmt::format("'{}' episode {} feature {}", data.path, meta.index, key));
    }
    if (!skipped.empty()) ep.metadata["skipped_obs"] = fmt::format("{}", fmt::join(skipped, "; "));
  }

  /// The episode's `timestamp` values when they are irregular at fps (data/timestamps.h), else
  /// empty. Non-finite or non-increasing timestamps are errors naming the file, episode, frame.
  std::vector<double> irregular_timestamps(const DataFile& data, int64_t begin,
                                           const EpisodeMeta& meta) const {
    if (data.timestamp.empty()) return {};
    if (static_cast<int64_t>(data.timestamp.size()) < begin + meta.length) {
      fail("'{}': column 'timestamp' has {} rows, episode {} needs rows [{}, {})", data.path,
           data.timestamp.size(), meta.index, begin, begin + meta.length);
    }
    auto first = data.timestamp.begin() + begin;
    std::vector<double> times(first, first + meta.length);
    check_timestamps(times, meta.length,
                     fmt::format("'{}': episode {} column 'timestamp'", data.path, meta.index));
    if (is_regular(times, info_.fps)) return {};
    return times;
  }

  std::string task_of(const EpisodeMeta& meta, const DataFile& data, int64_t begin) {
    std::string task;
    for (const std::string& t : meta.tasks) task += (task.empty() ? "" : "; ") + t;
    if (!task.empty() || data.task_index.empty()) return task;
    std::call_once(tasks_loaded_, [&] { tasks_ = lerobot::read_tasks(dir_, info_); });
    auto it = tasks_.find(data.task_index[static_cast<size_t>(begin)]);
    return it == tasks_.end() ? std::string() : it->second;
  }

  std::string dir_;
  LoadOptions options_;
  Info info_;
  std::string action_key_;
  int64_t action_dim_ = 0;
  std::vector<std::string> action_names_;
  std::map<std::string, int64_t> observation_widths_;
  std::vector<std::string> video_keys_;   ///< video features read (load_images)
  std::map<int64_t, std::string> tasks_;  ///< meta/tasks, read once when first needed
  std::once_flag tasks_loaded_;
};

}  // namespace

Dataset read_lerobot(const std::string& dir, const LoadOptions& options) {
  std::vector<Episode> episodes;
  Dataset ds =
      read_lerobot_each(dir, options, [&](Episode&& e) { episodes.push_back(std::move(e)); });
  ds.episodes = std::move(episodes);
  return ds;
}

Dataset read_lerobot_each(const std::string& dir, const LoadOptions& options,
                          const EpisodeSink& sink) {
  return Reader(dir, options).read_each(sink);
}

}  // namespace trajcat::data
