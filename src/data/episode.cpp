#include "trajcat/data/episode.h"

#include <algorithm>
#include <cmath>

#include "data/array_rows.h"
#include "trajcat/core/error.h"
#include "trajcat/data/timestamps.h"

namespace trajcat::data {

const char* to_string(ActionKind kind) {
  switch (kind) {
    case ActionKind::kAbsolute:
      return "absolute";
    case ActionKind::kDelta:
      return "delta";
    case ActionKind::kGripper:
      return "gripper";
  }
  return "absolute";
}

ActionKind parse_action_kind(const std::string& text) {
  if (text == "absolute") return ActionKind::kAbsolute;
  if (text == "delta") return ActionKind::kDelta;
  if (text == "gripper") return ActionKind::kGripper;
  fail("unknown action kind '{}': expected absolute, delta or gripper", text);
}

ActionKind Episode::kind(int64_t d) const {
  if (action_kinds.empty()) return ActionKind::kAbsolute;
  return action_kinds.at(static_cast<size_t>(d));
}

double Episode::duration_s() const {
  if (!(fs > 0)) return 0.0;
  if (timestamps.size() >= 2) return timestamps.back() - timestamps.front() + 1.0 / fs;
  return static_cast<double>(num_frames()) / fs;
}

double Episode::time_of(int64_t t) const {
  if (!timestamps.empty()) {
    return timestamps.at(static_cast<size_t>(t)) - timestamps.front();
  }
  return fs > 0 ? static_cast<double>(t) / fs : 0.0;
}

std::string Episode::where() const {
  return fmt::format("{} episode {}", source.empty() ? std::string("<memory>") : source, index);
}

void Episode::validate(bool require_rate, bool check_finite) const {
  TRAJCAT_CHECK((!require_rate && fs == 0.0) || (std::isfinite(fs) && fs > 0),
                "{}: rate must be a positive number of Hz, got {}", where(), fs);
  TRAJCAT_CHECK(actions.rows >= 1, "{}: has no frames", where());
  TRAJCAT_CHECK(actions.cols >= 1, "{}: action dimension is 0", where());
  TRAJCAT_CHECK(actions.values.size() == static_cast<size_t>(actions.rows * actions.cols),
                "{}: action buffer holds {} values, expected {}x{}", where(), actions.values.size(),
                actions.rows, actions.cols);
  TRAJCAT_CHECK(action_kinds.empty() || static_cast<int64_t>(action_kinds.size()) == actions.cols,
                "{}: {} action kinds for action dimension {}", where(), action_kinds.size(),
                actions.cols);
  TRAJCAT_CHECK(action_names.empty() || static_cast<int64_t>(action_names.size()) == actions.cols,
                "{}: {} action names for action dimension {}", where(), action_names.size(),
                actions.cols);
  for (const auto& [name, stream] : observations) {
    TRAJCAT_CHECK(stream.rows == actions.rows,
                  "{}: observation '{}' has {} frames, actions have {}", where(), name, stream.rows,
                  actions.rows);
    TRAJCAT_CHECK(stream.values.size() == static_cast<size_t>(stream.rows * stream.cols),
                  "{}: observation '{}' buffer size mismatch", where(), name);
  }
  for (const auto& [name, stream] : images) {
    check_image_stream(stream, where(), name);
    TRAJCAT_CHECK(stream.frames == actions.rows,
                  "{}: image stream '{}' has {} frames, actions have {}", where(), name,
                  stream.frames, actions.rows);
  }
  if (!timestamps.empty()) check_timestamps(timestamps, actions.rows, where());
  if (!check_finite) return;
  for (int64_t t = 0; t < actions.rows; ++t) {
    const float* r = actions.row(t);
    for (int64_t d = 0; d < actions.cols; ++d) {
      if (!std::isfinite(r[d])) {
        fail("{}: action at step {} dimension {} is {}", where(), t, d,
             std::isnan(r[d]) ? "NaN" : "Inf");
      }
    }
  }
}

int64_t Dataset::num_frames() const {
  int64_t total = 0;
  for (const auto& e : episodes) total += e.num_frames();
  return total;
}

int64_t Dataset::action_dim() const {
  TRAJCAT_CHECK(!episodes.empty(), "{}: dataset has no episodes", source);
  int64_t d = episodes.front().action_dim();
  for (const auto& e : episodes) {
    TRAJCAT_CHECK(e.action_dim() == d, "{}: action dimension {} differs from {} of {}", e.where(),
                  e.action_dim(), d, episodes.front().where());
  }
  return d;
}

std::vector<double> Dataset::rates() const {
  std::vector<double> r;
  for (const auto& e : episodes) {
    if (std::find(r.begin(), r.end(), e.fs) == r.end()) r.push_back(e.fs);
  }
  std::sort(r.begin(), r.end());
  return r;
}

void Dataset::validate(bool require_rate, bool check_finite) const {
  TRAJCAT_CHECK(!episodes.empty(), "{}: dataset has no episodes", source);
  for (const auto& e : episodes) e.validate(require_rate, check_finite);
  action_dim();
}

Episode slice_frames(const Episode& episode, int64_t begin, int64_t end) {
  const int64_t frames = episode.num_frames();
  if (end < 0) end = frames;
  TRAJCAT_CHECK(begin >= 0 && begin < end && end <= frames,
                "{}: frames {}:{} are not inside its {} frames (expected 0 <= begin < end <= {})",
                episode.where(), begin, end, frames, frames);
  Episode out;
  out.actions = detail::slice_rows(episode.actions, begin, end);
  for (const auto& [name, stream] : episode.observations) {
    out.observations[name] = detail::slice_rows(stream, begin, end);
  }
  for (const auto& [name, stream] : episode.images) {
    out.images[name] = slice_frames(stream, begin, end);
  }
  if (!episode.timestamps.empty()) {
    out.timestamps.assign(episode.timestamps.begin() + begin, episode.timestamps.begin() + end);
  }
  out.fs = episode.fs;
  out.action_kinds = episode.action_kinds;
  out.action_names = episode.action_names;
  out.task = episode.task;
  out.source = episode.source;
  out.index = episode.index;
  out.metadata = episode.metadata;
  return out;
}

}  // namespace trajcat::data
