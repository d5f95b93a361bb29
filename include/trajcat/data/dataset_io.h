#pragma once
/// Loading and saving datasets, with the format detected from the path.
///
///   Dataset ds = load_dataset("../shared/data/lerobot-g1-pick-bottle");
///   save_dataset(ds, "out.hdf5");  // robomimic layout, fs recorded in attrs
///
/// Detection (detect_format):
///   directory with meta/info.json            → LeRobot (v2.1 or v3.0, from codebase_version)
///   directory with .zgroup / .zarray, *.zarr → zarr v2 (diffusion-policy layout)
///   *.hdf5 / *.h5 or HDF5 signature          → robomimic / MimicGen / old robosuite HDF5
///   *.csv                                    → CSV (header row)
/// Anything else is a trajcat::Error naming the path.

#include <functional>
#include <string>

#include "trajcat/data/episode.h"
#include "trajcat/data/episode_selection.h"

namespace trajcat::data {

enum class Format { kLeRobot, kZarr, kHdf5, kCsv };

const char* to_string(Format format);
/// Throws trajcat::Error when the path is missing or its format is not recognized.
Format detect_format(const std::string& path);

struct LoadOptions {
  /// Rate in Hz to use when the source records none (old robosuite HDF5, CSV without a time
  /// column). 0 = none given. When the source records a rate and this differs, load fails.
  double fs = 0.0;
  /// When false, a source without a recorded rate and no `fs` loads with fs = 0 (for inspect);
  /// otherwise that is an error asking for the rate (rate_flag).
  bool require_rate = true;
  /// The command-line flag that sets `fs`, named by the errors that ask for a rate ("--fs";
  /// "--input-fs" where --fs means the rates to evaluate at).
  std::string rate_flag = "--fs";
  /// When false, NaN/Inf actions load as they are (for inspect, which counts them).
  bool check_finite = true;
  EpisodeSelection episodes;      ///< which episodes to load (default: all)
  bool load_observations = true;  ///< read observation streams too
  /// With load_observations: read camera image streams too (Episode::images). They can be
  /// hundreds of MB, so commands that need only low-dimensional streams switch this off.
  bool load_images = true;
  /// LeRobot video features: frames scaled to video_width × video_height (0 × 0 = the file's
  /// size; a 640 × 480 camera at 30 fps holds 550 MB of RGB per 20-s episode), each step's frame
  /// the one within video_tolerance_s of its timestamp (LeRobot's own default, 1e-4 s).
  int64_t video_width = 0;
  int64_t video_height = 0;
  double video_tolerance_s = 1e-4;
  std::string action_key;  ///< override the action column/dataset name ("" = default)
  /// Threads decoding a LeRobot set's data files side by side (0 = one per core, at most 8;
  /// 1 = in order on the calling thread). Episodes come back in index order whatever the count.
  int threads = 0;
};

/// Reads a dataset and validates it (Dataset::validate): non-finite actions, inconsistent
/// dimensions and bad rates are errors naming file, episode and step.
Dataset load_dataset(const std::string& path, const LoadOptions& options = {});

/// Receives the episodes of a dataset read as a stream, in order.
using EpisodeSink = std::function<void(Episode&&)>;

/// Reads like load_dataset but hands each episode, validated (and its action dimension checked
/// against the first's), to `sink` in order as soon as it is read, so the sink's work (writing
/// it out) overlaps the reading of later ones: a LeRobot set's data files decode on
/// LoadOptions::threads worker threads while the sink runs on the calling thread; other formats
/// are read whole first. Returns the dataset's format and source with no episodes; an error
/// (the reader's, the validation's or the sink's) stops the stream and is thrown.
Dataset stream_dataset(const std::string& path, const LoadOptions& options,
                       const EpisodeSink& sink);

/// Throws trajcat::Error unless `path` is a writable robomimic HDF5 target (.hdf5/.h5 in an
/// existing directory): lets commands fail before doing any work.
void check_output_path(const std::string& path);

/// Writes robomimic-layout HDF5 atomically (see robomimic_hdf5.h). Throws trajcat::Error.
void save_dataset(const Dataset& dataset, const std::string& path);

}  // namespace trajcat::data
