#pragma once
/// robomimic / MimicGen HDF5 (and the older robosuite demo layout):
///   /data attrs: env_args (JSON, robomimic), total; trajcat also writes fs (Hz), trajcat_version
///   /data/demo_N/actions [T, D] (float32 or float64), /data/demo_N/obs/<name> [T, k],
///   /data/demo_N attrs num_samples; optional rewards, dones, states [T, S].
///   Optional /data/demo_N/timestamps (or timestamp) [T] seconds: kept on the Episode when
///   irregular at the demo's rate (data/timestamps.h); they give the rate when the file records
///   none. Non-finite or non-increasing timestamps are errors naming the demo and step.
/// Older robosuite files (data/demo_N/{actions, states, joint_torques}, attrs env, env_info)
/// have no obs group and no rate: states and joint_torques become observation streams and the
/// rate comes from LoadOptions::fs.
/// Demos are ordered by their number (demo_2 before demo_10).

#include <string>

#include "trajcat/data/dataset_io.h"

namespace trajcat::data {

Dataset read_hdf5(const std::string& path, const LoadOptions& options);

/// Writes the robomimic layout atomically: actions float32, obs/<name> float32, attrs fs,
/// num_samples, total, env_args (from episode metadata "env_args" or a minimal JSON), and the
/// action kinds/names as JSON attrs, and demo_N/timestamps float64 [T] for timestamped episodes,
/// so a round trip preserves them.
void write_robomimic_hdf5(const Dataset& dataset, const std::string& path);

}  // namespace trajcat::data
