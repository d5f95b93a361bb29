#pragma once
/// robomimic / MimicGen HDF5 (and the older robosuite demo layout):
///   /data attrs: env_args (JSON, robomimic), total; trajcat also writes fs (Hz), trajcat_version
///   /data/demo_N/actions [T, D] (float32 or float64), /data/demo_N/obs/<name> [T, k],
///   /data/demo_N/obs/<camera>_image uint8 [T, H, W, C] → Episode::images
///   (LoadOptions::load_images), /data/demo_N attrs num_samples; optional rewards, dones, states
///   [T, S]. Optional /data/demo_N/timestamps (or timestamp) [T] seconds: kept on the Episode when
///   irregular at the demo's rate (data/timestamps.h); they give the rate when the file records
///   none. Non-finite or non-increasing timestamps are errors naming the demo and step.
/// Older robosuite files (data/demo_N/{actions, states, joint_torques}, attrs env, env_info)
/// have no obs group and no rate: states and joint_torques become observation streams and the
/// rate comes from LoadOptions::fs.
/// Demos are ordered by their number (demo_2 before demo_10).

#include <memory>
#include <string>

#include "trajcat/data/dataset_io.h"

namespace trajcat::data {

/// Reads the file in an isolated child process (core/isolated_call.h) and ships the dataset
/// back (data/dataset_wire.h): libhdf5 1.10 segfaults on some corrupt files (a damaged
/// symbol table, a damaged global heap behind a variable-length string), and such a crash
/// becomes a trajcat::Error naming the file instead of killing the caller. TRAJCAT_ISOLATE=0
/// in the environment reads in-process (debugging). Errors of the reader itself come back
/// unchanged.
Dataset read_hdf5(const std::string& path, const LoadOptions& options);

/// The same reader in this process, no isolation: only for files trajcat wrote itself, the
/// fuzz harness and the load bench. A corrupt file can crash the process inside libhdf5.
Dataset read_hdf5_in_process(const std::string& path, const LoadOptions& options);

/// Writes the robomimic layout atomically: actions float32, obs/<name> float32, image streams
/// as obs/<name> uint8 [T, H, W, C] (one frame per chunk, gzip), attrs fs, num_samples, total,
/// env_args (from episode metadata "env_args" or a minimal JSON with robomimic's gym type 2),
/// the action kinds/names as JSON attrs, and demo_N/timestamps float64 [T] for timestamped
/// episodes, so a round trip preserves them. rewards and dones, which robomimic's dataset code
/// reads by default, are written as 0 (dones 1 at the last step) when the episode has none,
/// and named in the demo attribute trajcat_filled, which the reader honours. The source
/// attribute is the source's file name (no directories of the writing machine).
void write_robomimic_hdf5(const Dataset& dataset, const std::string& path);

/// The same file written one episode at a time, for sources read as a stream
/// (stream_dataset): add() validates an episode (and its action dimension against the first)
/// and writes it as the next demo; commit() writes the /data attributes from the episodes added
/// and renames the file onto `path`. Destroyed without commit() (an error on the way), it
/// leaves nothing: `path` keeps what it held. Each call holds hdf5::library_lock() while it is
/// inside libhdf5, so other HDF5 files may be read between calls. Throws trajcat::Error naming
/// `path`.
class RobomimicWriter {
 public:
  explicit RobomimicWriter(const std::string& path);
  ~RobomimicWriter();
  RobomimicWriter(const RobomimicWriter&) = delete;
  RobomimicWriter& operator=(const RobomimicWriter&) = delete;

  void add(const Episode& episode);
  void commit();

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace trajcat::data
