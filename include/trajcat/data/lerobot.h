#pragma once
/// LeRobot datasets, v2.1 and v3.0 (https://github.com/huggingface/lerobot dataset layout):
///   meta/info.json        codebase_version, fps, features, data_path template, chunks_size
///   v2.1: meta/episodes.jsonl (episode_index, tasks, length), meta/tasks.jsonl,
///         data/chunk-XXX/episode_XXXXXX.parquet   (one file per episode)
///   v3.0: meta/episodes/chunk-XXX/file-XXX.parquet (episode_index, length, data/chunk_index,
///         data/file_index, dataset_from_index, dataset_to_index, ...), meta/tasks.parquet,
///         data/chunk-XXX/file-XXX.parquet          (many episodes per file)
/// Parquet columns used: `action` (fixed-length list<float>), observation.* float features
/// (lists or scalars), `episode_index`, `frame_index`, `timestamp`, `task_index`.
/// Episodes get fs = info.json fps, action names from features.action.names.

#include <string>

#include "trajcat/data/dataset_io.h"

namespace trajcat::data {

/// Reads the LeRobot dataset rooted at `dir`. Throws trajcat::Error naming the file and field
/// on a malformed info.json, a missing data file, a parquet file the reader cannot decode, an
/// episode whose frame count disagrees with the metadata, or a wrong action width.
Dataset read_lerobot(const std::string& dir, const LoadOptions& options);

/// The same, handing each episode to `sink` in index order as soon as its data file is decoded
/// (files decode on LoadOptions::threads worker threads ahead of the sink, which runs on the
/// calling thread). Returns the format and source with no episodes. Episodes are not validated
/// here (stream_dataset does that).
Dataset read_lerobot_each(const std::string& dir, const LoadOptions& options,
                          const EpisodeSink& sink);

}  // namespace trajcat::data
