#pragma once
/// Which episodes of a source to use: "0-89", "90-99", "0,3,7-9". Indices are the episode's
/// position in its source (LeRobot episode_index, robomimic demo order, zarr episode number).

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace trajcat::data {

class EpisodeSelection {
 public:
  /// Selects every episode.
  EpisodeSelection() = default;
  /// Parses a comma-separated list of indices and inclusive ranges "a-b". Throws trajcat::Error
  /// on malformed text, negative indices or a range whose end precedes its start.
  static EpisodeSelection parse(const std::string& text);

  bool all() const { return ranges_.empty(); }
  bool contains(int64_t index) const;
  /// Throws trajcat::Error when the selection names an index ≥ `available` (nothing to select).
  void check_within(int64_t available, const std::string& where) const;
  std::string to_string() const;

 private:
  std::vector<std::pair<int64_t, int64_t>> ranges_;  // inclusive
};

}  // namespace trajcat::data
