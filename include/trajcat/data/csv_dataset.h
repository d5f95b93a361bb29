#pragma once
/// CSV demonstrations: a header row, one row per step.
///   optional `episode` (or `episode_index`) column: rows with the same value form an episode
///   optional `time`/`timestamp` column (seconds, finite, increasing): when every step is within
///   1% of the median the rate is 1 / median step; otherwise the episode is an irregular log
///   and keeps the column as Episode::timestamps, with its mean rate as the nominal fs
///   (data/timestamps.h; LoadOptions::fs may set the nominal rate within 10% of the mean).
///   Without the column LoadOptions::fs gives the rate
///   action columns: `action_0..action_{D-1}` or `action.<name>`; when there are none, every
///   remaining numeric column is an action dimension
///   `obs.<stream>_<i>` / `obs.<stream>.<name>` columns become observation streams
/// Errors name the file, line and column.

#include <string>

#include "trajcat/data/dataset_io.h"

namespace trajcat::data {

Dataset read_csv(const std::string& path, const LoadOptions& options);

}  // namespace trajcat::data
