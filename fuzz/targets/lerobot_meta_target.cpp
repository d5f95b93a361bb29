#include <filesystem>

#include "data/lerobot_meta.h"
#include "fuzz/targets.h"
#include "trajcat/core/error.h"

namespace trajcat::fuzz {

/// Input: info.json, episodes.jsonl and tasks.jsonl, split at kSeparator.
int lerobot_meta(const uint8_t* data, size_t size) {
  const std::vector<std::string> parts = split_input(data, size, 3);
  const std::string dir = scratch_dir() + "/lerobot";
  std::filesystem::create_directories(dir + "/meta");
  write_bytes(dir + "/meta/info.json", parts[0]);
  write_bytes(dir + "/meta/episodes.jsonl", parts[1]);
  write_bytes(dir + "/meta/tasks.jsonl", parts[2]);
  try {
    data::lerobot::Info info = data::lerobot::read_info(dir);
    try {
      (void)data::lerobot::read_episodes(dir, info);
    } catch (const Error&) {
    }
    try {
      (void)data::lerobot::read_tasks(dir, info);
    } catch (const Error&) {
    }
    try {
      (void)data::lerobot::expand_path_template(
          info.data_path,
          {{"episode_chunk", 1}, {"episode_index", 2}, {"chunk_index", 3}, {"file_index", 4}},
          "fuzz");
    } catch (const Error&) {
    }
  } catch (const Error&) {
  }
  return 0;
}

}  // namespace trajcat::fuzz
