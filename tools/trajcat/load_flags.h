#pragma once
/// The flags every data-reading subcommand shares: --fs, --episodes, --action-key,
/// --action-kinds, --no-obs, --no-images, --video-size.

#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "trajcat/data/dataset_io.h"

namespace trajcat::cli {

struct LoadFlags {
  double fs = 0.0;
  std::string episodes;
  std::string action_key;
  std::string action_kinds;
  bool no_obs = false;
  bool no_images = false;
  std::vector<int64_t> video_size;  ///< {width, height} of decoded video frames, or empty
  std::string fs_flag = "--fs";     ///< the rate flag's name (add_to), named by load errors

  /// Registers the flags on `command`. `fs_flag` names the rate flag ("--fs" or "--input-fs").
  void add_to(CLI::App& command, const std::string& fs_flag = "--fs");
  data::LoadOptions options() const;
  /// load_dataset + the --action-kinds override.
  data::Dataset load(const std::string& path, bool require_rate = true,
                     bool check_finite = true) const;
  /// stream_dataset + the --action-kinds override, episode by episode.
  data::Dataset stream(const std::string& path, const data::EpisodeSink& sink) const;
};

/// Parses "delta*6,gripper" / "absolute,absolute,gripper" into one kind per dimension.
/// Throws trajcat::Error on unknown kinds or when the count differs from `dim`.
std::vector<data::ActionKind> parse_action_kinds(const std::string& text, int64_t dim);

}  // namespace trajcat::cli
