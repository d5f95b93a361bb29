#include "load_flags.h"

#include "flag_checks.h"
#include "trajcat/core/error.h"

namespace trajcat::cli {

void LoadFlags::add_to(CLI::App& command, const std::string& fs_flag) {
  this->fs_flag = fs_flag;
  command
      .add_option(fs_flag, fs,
                  "control rate in Hz of the input, for sources that record none "
                  "(old robosuite HDF5, zarr, CSV without a time column)")
      ->check(rate_hz());
  command
      .add_option("--episodes", episodes, "episodes to read, e.g. 0-89 or 0,3,7-9 (default all)")
      ->check(episode_list());
  command.add_option("--action-key", action_key,
                     "name of the action column/dataset (default: action)");
  command.add_option("--action-kinds", action_kinds,
                     "per-dimension semantics, e.g. 'delta*6,gripper' (default: from the file, "
                     "else absolute)");
  command.add_flag("--no-obs", no_obs, "skip observation streams");
  command.add_flag("--no-images", no_images, "skip camera image streams (and videos)");
  command
      .add_option("--video-size", video_size,
                  "LeRobot videos: scale decoded frames to W H pixels (default: the file's size)")
      ->expected(2)
      ->check(CLI::Range(8, 4096));
}

data::LoadOptions LoadFlags::options() const {
  data::LoadOptions o;
  o.fs = fs;
  o.rate_flag = fs_flag;
  o.episodes = data::EpisodeSelection::parse(episodes);
  o.action_key = action_key;
  o.load_observations = !no_obs;
  o.load_images = !no_images;
  if (video_size.size() == 2) {
    o.video_width = video_size[0];
    o.video_height = video_size[1];
  }
  return o;
}

data::Dataset LoadFlags::load(const std::string& path, bool require_rate, bool check_finite) const {
  data::LoadOptions o = options();
  o.require_rate = require_rate;
  o.check_finite = check_finite;
  data::Dataset ds = data::load_dataset(path, o);
  if (!action_kinds.empty()) {
    auto kinds = parse_action_kinds(action_kinds, ds.action_dim());
    for (auto& e : ds.episodes) e.action_kinds = kinds;
  }
  return ds;
}

data::Dataset LoadFlags::stream(const std::string& path, const data::EpisodeSink& sink) const {
  std::vector<data::ActionKind> kinds;
  return data::stream_dataset(path, options(), [&](data::Episode&& e) {
    if (!action_kinds.empty()) {
      if (kinds.empty()) kinds = parse_action_kinds(action_kinds, e.action_dim());
      e.action_kinds = kinds;
    }
    sink(std::move(e));
  });
}

std::vector<data::ActionKind> parse_action_kinds(const std::string& text, int64_t dim) {
  std::vector<data::ActionKind> kinds;
  size_t start = 0;
  while (start <= text.size()) {
    size_t comma = text.find(',', start);
    std::string item =
        text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    int64_t repeat = 1;
    size_t star = item.find('*');
    if (star != std::string::npos) {
      std::string count = item.substr(star + 1);
      TRAJCAT_CHECK(!count.empty() && count.find_first_not_of("0123456789") == std::string::npos &&
                        count.size() < 6,
                    "--action-kinds '{}': '{}' is not a repeat count", text, count);
      repeat = std::stoll(count);
      item = item.substr(0, star);
    }
    data::ActionKind kind = data::parse_action_kind(item);
    for (int64_t i = 0; i < repeat; ++i) kinds.push_back(kind);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  TRAJCAT_CHECK(static_cast<int64_t>(kinds.size()) == dim,
                "--action-kinds '{}' gives {} kinds but the actions have {} dimensions", text,
                kinds.size(), dim);
  return kinds;
}

}  // namespace trajcat::cli
