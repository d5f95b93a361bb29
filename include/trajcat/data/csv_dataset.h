#pragma once
/// CSV demonstrations: a header row, one row per step.
///   optional `episode` (or `episode_index`) column: rows with the same value form an episode
///   optional `time`/`timestamp` column (seconds): the rate is 1 / median step, and must be
///   uniform within 1%; otherwise LoadOptions::fs gives the rate
///   action columns: `action_0..action_{D-1}` or `action.<name>`; when there are none, every
///   remaining numeric column is an action dimension
///   `obs.<stream>_<i>` / `obs.<stream>.<name>` columns become observation streams
/// Errors name the file, line and column.

#include <string>

#include "trajcat/data/dataset_io.h"

namespace trajcat::data {

Dataset read_csv(const std::string& path, const LoadOptions& options);

}  // namespace trajcat::data
