#include "trajcat/data/robomimic_hdf5.h"
#include "trajcat/core/message_text.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <utility>

#include <fmt/ranges.h>
#include <nlohmann/json.hpp>

#include "data/hdf5_handles.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/isolated_call.h"
#include "trajcat/data/dataset_wire.h"
#include "trajcat/data/timestamps.h"

namespace trajcat::data {
namespace {

using nlohmann::json;

constexpr const char* kTrajcatVersion = "0.1.0";
/// robomimic's EnvType values (robomimic/envs/env_base.py): 1 robosuite, 2 gym, 3 iGibson.
constexpr int kRobomimicGymType = 2;
/// Streams robomimic keeps beside actions rather than under obs/.
constexpr const char* kTopLevelStreams[] = {"rewards", "dones", "states"};

bool is_top_level_stream(const std::string& name) {
  return std::find(std::begin(kTopLevelStreams), std::end(kTopLevelStreams), name) !=
         std::end(kTopLevelStreams);
}

std::string shape_text(const std::vector<int64_t>& shape) {
  return shape.empty() ? "scalar" : fmt::format("[{}]", fmt::join(shape, ", "));
}

json parse_json(const std::string& text, const std::string& where, const std::string& field) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {
    fail("{}: attribute '{}' is not valid JSON: {}", where, field, describe_json_error(e));
  }
}

/// "demo_12" → 12; nullopt for anything else.
std::optional<int64_t> demo_number(const std::string& name) {
  const std::string prefix = "demo_";
  if (name.size() <= prefix.size() || name.size() > prefix.size() + 15 ||
      name.compare(0, prefix.size(), prefix) != 0) {
    return std::nullopt;
  }
  for (size_t i = prefix.size(); i < name.size(); ++i) {
    if (!std::isdigit(static_cast<unsigned char>(name[i]))) return std::nullopt;
  }
  return std::stoll(name.substr(prefix.size()));
}

std::vector<std::string> sorted_demos(hid_t data) {
  std::vector<std::pair<int64_t, std::string>> demos;
  for (auto& name : hdf5::child_names(data)) {
    if (auto n = demo_number(name);
        n && hdf5::object_kind(data, name) == hdf5::ObjectKind::kGroup) {
      demos.emplace_back(*n, std::move(name));
    }
  }
  std::sort(demos.begin(), demos.end());
  std::vector<std::string> names;
  for (auto& [n, name] : demos) names.push_back(std::move(name));
  return names;
}

/// What /data says about every demo.
struct FileInfo {
  std::optional<double> fs;       ///< /data fs, else env_args env_kwargs.control_freq
  std::string task;               ///< env_args env_name, else attr env
  std::string env_args;           ///< env_args JSON text, else env_info (old robosuite)
  bool robosuite_layout = false;  ///< env_info without env_args
  /// robosuite delta controller (controller_configs.control_delta) and its arm action width:
  /// OSC_POSE / IK_POSE 6, OSC_POSITION 3; 0 when not a delta controller.
  int64_t delta_arm_dims = 0;
};

/// Action kinds implied by a robosuite delta controller: the arm dimensions are per-step
/// deltas, one extra trailing dimension is the gripper. Empty when the width does not fit.
std::vector<ActionKind> controller_action_kinds(int64_t arm_dims, int64_t action_dim) {
  if (arm_dims == 0 || (action_dim != arm_dims && action_dim != arm_dims + 1)) return {};
  std::vector<ActionKind> kinds(static_cast<size_t>(arm_dims), ActionKind::kDelta);
  if (action_dim == arm_dims + 1) kinds.push_back(ActionKind::kGripper);
  return kinds;
}

int64_t delta_arm_dims(const json& meta) {
  const json* controller = nullptr;
  if (meta.contains("controller_configs")) controller = &meta["controller_configs"];
  if (meta.contains("env_kwargs") && meta["env_kwargs"].is_object() &&
      meta["env_kwargs"].contains("controller_configs")) {
    controller = &meta["env_kwargs"]["controller_configs"];
  }
  if (!controller || !controller->is_object()) return 0;
  const json& delta = controller->value("control_delta", json(false));
  if (!delta.is_boolean() || !delta.get<bool>()) return 0;
  const std::string type = controller->value("type", std::string());
  if (type == "OSC_POSE" || type == "IK_POSE") return 6;
  if (type == "OSC_POSITION") return 3;
  return 0;
}

FileInfo read_file_info(hid_t data) {
  const std::string where = hdf5::describe(data);
  FileInfo info;
  info.fs = hdf5::read_number_attribute(data, "fs");
  std::optional<std::string> env_args = hdf5::read_string_attribute(data, "env_args");
  std::optional<std::string> env_info = hdf5::read_string_attribute(data, "env_info");
  const char* field = env_args ? "env_args" : "env_info";
  if (env_args || env_info) {
    info.env_args = env_args ? *env_args : *env_info;
    info.robosuite_layout = !env_args;
    json meta = parse_json(info.env_args, where, field);
    if (meta.is_object()) {
      if (meta.contains("env_name") && meta["env_name"].is_string()) {
        info.task = meta["env_name"].get<std::string>();
      }
      info.delta_arm_dims = delta_arm_dims(meta);
      const json& kwargs = meta.value("env_kwargs", json::object());
      if (!info.fs && kwargs.is_object() && kwargs.contains("control_freq") &&
          kwargs["control_freq"].is_number()) {
        info.fs = kwargs["control_freq"].get<double>();
      }
    }
  }
  if (info.task.empty()) {
    if (auto env = hdf5::read_string_attribute(data, "env")) info.task = *env;
  }
  return info;
}

double resolve_rate(std::optional<double> recorded, const LoadOptions& options,
                    const std::string& path, const std::string& where) {
  if (recorded) {
    TRAJCAT_CHECK(std::isfinite(*recorded) && *recorded > 0,
                  "{}: recorded rate fs = {} Hz is not a positive number", where, *recorded);
    if (options.fs > 0 && std::abs(options.fs - *recorded) > 1e-9 * *recorded) {
      fail(
          "{}: the file records a rate of {} Hz but {} Hz was given ({}); drop {}, or "
          "resample after loading",
          where, *recorded, options.fs, options.rate_flag, options.rate_flag);
    }
    return *recorded;
  }
  if (options.fs > 0) return options.fs;
  TRAJCAT_CHECK(!options.require_rate,
                "'{}' records no control rate (no fs attribute and no env_args "
                "env_kwargs.control_freq): pass the rate with {} <Hz>",
                path, options.rate_flag);
  return 0.0;
}

/// Kind of the object at a '/'-separated path below `location`.
hdf5::ObjectKind kind_at(hid_t location, const std::string& path) {
  size_t slash = 0;
  while ((slash = path.find('/', slash + 1)) != std::string::npos) {
    if (hdf5::object_kind(location, path.substr(0, slash)) != hdf5::ObjectKind::kGroup) {
      return hdf5::ObjectKind::kMissing;
    }
  }
  return hdf5::object_kind(location, path);
}

Array2f to_matrix(std::vector<float> values, int64_t rows, int64_t cols) {
  Array2f m;
  m.rows = rows;
  m.cols = cols;
  m.values = std::move(values);
  return m;
}

template <typename T, typename Parse>
std::vector<T> read_json_list(hid_t demo, hid_t data, const std::string& field,
                              const std::string& where, int64_t expected, Parse parse) {
  std::optional<std::string> text = hdf5::read_string_attribute(demo, field);
  if (!text) text = hdf5::read_string_attribute(data, field);
  if (!text) return {};
  json list = parse_json(*text, where, field);
  TRAJCAT_CHECK(list.is_array(), "{}: attribute '{}' should be a JSON list, got {}", where, field,
                printable(*text, 60));
  TRAJCAT_CHECK(static_cast<int64_t>(list.size()) == expected,
                "{}: attribute '{}' lists {} entries, expected {} (the action dimension)", where,
                field, list.size(), expected);
  std::vector<T> out;
  for (const json& item : list) {
    TRAJCAT_CHECK(item.is_string(), "{}: attribute '{}' should list strings, got {}", where, field,
                  printable(item.dump(), 40));
    try {
      out.push_back(parse(item.get<std::string>()));
    } catch (const Error& e) {
      fail("{}: attribute '{}': {}", where, field, e.what());
    }
  }
  return out;
}

/// A uint8 [T, H, W, C] dataset (C in 1..4) as image stream `name`.
void read_image_stream(Episode& episode, hid_t dataset, const std::string& name,
                       const std::vector<int64_t>& shape, const std::string& where) {
  TRAJCAT_CHECK(shape[0] == episode.actions.rows,
                "{}: image 'obs/{}' has {} frames but actions has {} (expected one per step)",
                where, name, shape[0], episode.actions.rows);
  ImageStream stream;
  stream.frames = shape[0];
  stream.height = shape[1];
  stream.width = shape[2];
  stream.channels = shape[3];
  stream.pixels = hdf5::read_bytes(dataset);
  check_image_stream(stream, where, name);
  TRAJCAT_CHECK(episode.images.emplace(name, std::move(stream)).second,
                "{}: two datasets give image stream '{}'", where, name);
}

/// Reads `name` below `group` as observation stream `stream`, or as an image stream when it is
/// uint8 [T, H, W, C] (skipped unless `load_images`); other ≥ 3-D, scalar and non-numeric
/// datasets are skipped and listed in `skipped`.
void read_stream(Episode& episode, hid_t group, const std::string& name, const std::string& field,
                 const std::string& where, bool load_images, std::vector<std::string>& skipped) {
  hdf5::Dataset dataset = hdf5::open_dataset(group, name);
  std::vector<int64_t> shape = hdf5::dataset_shape(dataset.get());
  if (!hdf5::is_numeric(dataset.get())) {
    skipped.push_back(field + " (not numeric)");
    return;
  }
  if (is_image_shape(shape) && hdf5::is_uint8(dataset.get())) {
    if (load_images) {
      read_image_stream(episode, dataset.get(), name, shape, where);
    } else {
      skipped.push_back(field + " " + shape_text(shape) + " (image, not loaded)");
    }
    return;
  }
  if (shape.empty() || shape.size() >= 3) {
    skipped.push_back(field + " " + shape_text(shape));
    return;
  }
  TRAJCAT_CHECK(shape[0] == episode.actions.rows,
                "{}: '{}' has {} rows but actions has {} (expected one row per step)", where, field,
                shape[0], episode.actions.rows);
  int64_t cols = shape.size() == 2 ? shape[1] : 1;
  Array2f stream = to_matrix(hdf5::read_floats(dataset.get()), shape[0], cols);
  TRAJCAT_CHECK(episode.observations.emplace(name, std::move(stream)).second,
                "{}: two datasets give observation stream '{}'", where, name);
}

/// Top-level streams the writer filled in for robomimic's loader (rewards, dones) that the
/// recording never had: attribute trajcat_filled, a JSON list of names.
std::vector<std::string> filled_streams(hid_t demo, const std::string& where) {
  std::optional<std::string> text = hdf5::read_string_attribute(demo, "trajcat_filled");
  if (!text) return {};
  json list = parse_json(*text, where, "trajcat_filled");
  TRAJCAT_CHECK(list.is_array(), "{}: attribute 'trajcat_filled' should be a JSON list", where);
  std::vector<std::string> names;
  for (const json& n : list) {
    TRAJCAT_CHECK(n.is_string(), "{}: attribute 'trajcat_filled' should list names", where);
    names.push_back(n.get<std::string>());
  }
  return names;
}

void read_observations(Episode& episode, hid_t demo, const std::string& where, bool load_images) {
  std::vector<std::string> skipped;
  bool has_obs = hdf5::object_kind(demo, "obs") == hdf5::ObjectKind::kGroup;
  if (has_obs) {
    hdf5::Group obs = hdf5::open_group(demo, "obs");
    for (const std::string& name : hdf5::child_names(obs.get())) {
      if (hdf5::object_kind(obs.get(), name) == hdf5::ObjectKind::kDataset) {
        read_stream(episode, obs.get(), name, "obs/" + name, where, load_images, skipped);
      } else {
        skipped.push_back("obs/" + name + " (not a dataset)");
      }
    }
  }
  std::vector<std::string> extra(std::begin(kTopLevelStreams), std::end(kTopLevelStreams));
  if (!has_obs) extra.push_back("joint_torques");  // old robosuite layout
  const std::vector<std::string> filled = filled_streams(demo, where);
  for (const std::string& name : extra) {
    if (std::find(filled.begin(), filled.end(), name) != filled.end()) continue;
    if (hdf5::object_kind(demo, name) == hdf5::ObjectKind::kDataset) {
      read_stream(episode, demo, name, name, where, load_images, skipped);
    }
  }
  if (!skipped.empty()) {
    episode.metadata["skipped_obs"] = fmt::format("{}", fmt::join(skipped, "; "));
  }
}

/// A demo's own `timestamps` (or `timestamp`) dataset, [T] or [T, 1] seconds, checked to be
/// finite and strictly increasing; empty when there is none.
std::vector<double> read_demo_timestamps(hid_t demo, const std::string& where) {
  for (const char* name : {"timestamps", "timestamp"}) {
    if (hdf5::object_kind(demo, name) != hdf5::ObjectKind::kDataset) continue;
    hdf5::Dataset dataset = hdf5::open_dataset(demo, name);
    std::vector<int64_t> shape = hdf5::dataset_shape(dataset.get());
    TRAJCAT_CHECK(shape.size() == 1 || (shape.size() == 2 && shape[1] == 1),
                  "{}: '{}' should be [T] seconds, got shape {}", where, name, shape_text(shape));
    std::vector<double> times = hdf5::read_doubles(dataset.get());
    check_timestamps(times, shape[0], fmt::format("{}/{}", where, name));
    return times;
  }
  return {};
}

Episode read_demo(hid_t data, const std::string& name, int64_t index, const FileInfo& info,
                  const std::string& path, const LoadOptions& options) {
  hdf5::Group demo = hdf5::open_group(data, name);
  const std::string where = hdf5::describe(demo.get());
  Episode episode;
  episode.source = path;
  episode.index = index;
  std::optional<double> demo_fs = hdf5::read_number_attribute(demo.get(), "fs");
  std::optional<double> recorded = demo_fs ? demo_fs : info.fs;
  std::vector<double> timestamps = read_demo_timestamps(demo.get(), where);
  if (!recorded && options.fs == 0.0 && timestamps.size() >= 2) {
    recorded = rate_from_timestamps(timestamps);
  }
  episode.fs = resolve_rate(recorded, options, path, where);

  const std::string action_key = options.action_key.empty() ? "actions" : options.action_key;
  TRAJCAT_CHECK(kind_at(demo.get(), action_key) == hdf5::ObjectKind::kDataset,
                "{}: no '{}' dataset (expected actions [T, D])", where, action_key);
  hdf5::Dataset actions = hdf5::open_dataset(demo.get(), action_key);
  std::vector<int64_t> shape = hdf5::dataset_shape(actions.get());
  TRAJCAT_CHECK(shape.size() == 2, "{}: '{}' should be a 2-D dataset [T, D], got shape {}", where,
                action_key, shape_text(shape));
  episode.actions = to_matrix(hdf5::read_floats(actions.get()), shape[0], shape[1]);
  if (auto num_samples = hdf5::read_number_attribute(demo.get(), "num_samples")) {
    TRAJCAT_CHECK(*num_samples == static_cast<double>(shape[0]),
                  "{}: attribute num_samples is {} but '{}' has {} rows", where, *num_samples,
                  action_key, shape[0]);
  }
  if (!timestamps.empty()) {
    TRAJCAT_CHECK(static_cast<int64_t>(timestamps.size()) == shape[0],
                  "{}: {} timestamps but '{}' has {} rows (expected one per step)", where,
                  timestamps.size(), action_key, shape[0]);
    if (episode.fs > 0 && !is_regular(timestamps, episode.fs)) {
      episode.timestamps = std::move(timestamps);
    }
  }
  episode.action_kinds = read_json_list<ActionKind>(demo.get(), data, "action_kinds", where,
                                                    shape[1], parse_action_kind);
  if (episode.action_kinds.empty()) {
    episode.action_kinds = controller_action_kinds(info.delta_arm_dims, shape[1]);
  }
  episode.action_names = read_json_list<std::string>(demo.get(), data, "action_names", where,
                                                     shape[1], [](std::string s) { return s; });
  std::optional<std::string> task = hdf5::read_string_attribute(demo.get(), "task");
  episode.task = task ? *task : info.task;

  if (!info.env_args.empty()) episode.metadata["env_args"] = info.env_args;
  if (auto extra = hdf5::read_string_attribute(demo.get(), "trajcat_metadata")) {
    json object = parse_json(*extra, where, "trajcat_metadata");
    TRAJCAT_CHECK(object.is_object(), "{}: attribute 'trajcat_metadata' should be a JSON object",
                  where);
    for (const auto& [key, value] : object.items()) {
      episode.metadata[key] = value.is_string() ? value.get<std::string>() : value.dump();
    }
  }
  if (auto source = hdf5::read_string_attribute(demo.get(), "source");
      source && !source->empty() && *source != path &&
      *source != std::filesystem::path(path).filename().string()) {
    episode.metadata["original_source"] = *source;
  }
  episode.metadata["demo"] = name;
  if (options.load_observations) {
    read_observations(episode, demo.get(), where, options.load_images);
  }
  return episode;
}

// ---------------------------------------------------------------------------------------------
// Writer

/// Rate shared by every episode, or nullopt when they differ or are unknown.
std::optional<double> common_rate(const Dataset& dataset) {
  double fs = dataset.episodes.front().fs;
  for (const Episode& e : dataset.episodes) {
    if (e.fs != fs) return std::nullopt;
  }
  return fs > 0 ? std::optional<double>(fs) : std::nullopt;
}

/// robomimic's env_args: an episode's own (robomimic-style) env_args, else a minimal one.
std::string env_args_for(const Dataset& dataset, std::optional<double> fs) {
  json meta;
  for (const Episode& e : dataset.episodes) {
    auto it = e.metadata.find("env_args");
    if (it == e.metadata.end()) continue;
    json candidate = json::parse(it->second, nullptr, /*allow_exceptions=*/false);
    if (candidate.is_object() && candidate.contains("type") && candidate.contains("env_name") &&
        candidate.value("env_kwargs", json()).is_object()) {
      meta = std::move(candidate);
      break;
    }
  }
  if (meta.is_null()) {
    std::string task;
    for (const Episode& e : dataset.episodes) {
      if (!e.task.empty()) {
        task = e.task;
        break;
      }
    }
    // robomimic's EnvType::GYM_TYPE: an env made by name. No simulator was recorded, so none is
    // claimed (robosuite's type 1 would make robomimic build a robosuite env of that name).
    meta = {{"env_name", task}, {"type", kRobomimicGymType}, {"env_kwargs", json::object()}};
  }
  if (fs) meta["env_kwargs"]["control_freq"] = *fs;
  return meta.dump();
}

void check_stream_name(const Episode& episode, const std::string& name) {
  TRAJCAT_CHECK(!name.empty() && name.find('/') == std::string::npos && name != "." && name != "..",
                "{}: observation stream '{}' cannot be an HDF5 dataset name (empty, '/' or dots)",
                episode.where(), name);
}

/// robomimic's SequenceDataset reads actions, rewards and dones by default: a recording without
/// rewards or dones gets rewards 0 and dones 0 but 1 at the last step, listed in the demo's
/// trajcat_filled attribute so that trajcat's reader leaves them out again.
void write_missing_reward_streams(hid_t demo, const Episode& episode) {
  const int64_t T = episode.num_frames();
  json filled = json::array();
  if (!episode.observations.count("rewards")) {
    std::vector<float> zeros(static_cast<size_t>(T), 0.0f);
    hdf5::write_floats(demo, "rewards", {T}, zeros.data());
    filled.push_back("rewards");
  }
  if (!episode.observations.count("dones")) {
    std::vector<float> dones(static_cast<size_t>(T), 0.0f);
    dones.back() = 1.0f;
    hdf5::write_floats(demo, "dones", {T}, dones.data());
    filled.push_back("dones");
  }
  if (!filled.empty()) hdf5::write_string_attribute(demo, "trajcat_filled", filled.dump());
}

void write_streams(hid_t demo, const Episode& episode) {
  hdf5::Group obs = hdf5::create_group(demo, "obs");
  for (const auto& [name, stream] : episode.observations) {
    check_stream_name(episode, name);
    if (is_top_level_stream(name)) {
      std::vector<int64_t> shape = {stream.rows, stream.cols};
      if (stream.cols == 1 && name != "states") shape.pop_back();  // robomimic: rewards [T]
      hdf5::write_floats(demo, name, shape, stream.values.data());
    } else {
      hdf5::write_floats(obs.get(), name, {stream.rows, stream.cols}, stream.values.data());
    }
  }
  for (const auto& [name, stream] : episode.images) {
    check_stream_name(episode, name);
    TRAJCAT_CHECK(!episode.observations.count(name),
                  "{}: '{}' is both an observation and an image stream", episode.where(), name);
    hdf5::write_compressed_bytes(obs.get(), name,
                                 {stream.frames, stream.height, stream.width, stream.channels},
                                 stream.pixels.data());
  }
  write_missing_reward_streams(demo, episode);
}

void write_demo(hid_t data, const Episode& episode, int64_t position) {
  hdf5::Group demo = hdf5::create_group(data, fmt::format("demo_{}", position));
  hdf5::write_floats(demo.get(), "actions", {episode.actions.rows, episode.actions.cols},
                     episode.actions.values.data());
  write_streams(demo.get(), episode);
  if (episode.has_timestamps()) {
    hdf5::write_doubles(demo.get(), "timestamps", {episode.num_frames()},
                        episode.timestamps.data());
  }
  hdf5::write_int_attribute(demo.get(), "num_samples", episode.num_frames());
  if (episode.fs > 0) hdf5::write_double_attribute(demo.get(), "fs", episode.fs);
  if (!episode.action_kinds.empty()) {
    json kinds = json::array();
    for (ActionKind k : episode.action_kinds) kinds.push_back(to_string(k));
    hdf5::write_string_attribute(demo.get(), "action_kinds", kinds.dump());
  }
  if (!episode.action_names.empty()) {
    hdf5::write_string_attribute(demo.get(), "action_names", json(episode.action_names).dump());
  }
  hdf5::write_string_attribute(demo.get(), "task", episode.task);
  // The file name only: an absolute path would record the writing machine's directories.
  hdf5::write_string_attribute(demo.get(), "source",
                               std::filesystem::path(episode.source).filename().string());
  json metadata = json::object();
  for (const auto& [key, value] : episode.metadata) {
    if (key != "demo") metadata[key] = value;
  }
  if (!metadata.empty()) {
    hdf5::write_string_attribute(demo.get(), "trajcat_metadata", metadata.dump());
  }
}

/// The /data attributes, from the episodes written (`headers`: their metadata, without data).
void write_data_attributes(hid_t data, const Dataset& headers, int64_t total_frames) {
  std::optional<double> fs = common_rate(headers);
  if (fs) hdf5::write_double_attribute(data, "fs", *fs);
  hdf5::write_int_attribute(data, "total", total_frames);
  hdf5::write_string_attribute(data, "env_args", env_args_for(headers, fs));
  hdf5::write_string_attribute(data, "trajcat_version", kTrajcatVersion);
}

/// An episode's metadata without its streams (what the /data attributes are made of).
Episode header_of(const Episode& e) {
  Episode h;
  h.fs = e.fs;
  h.task = e.task;
  h.source = e.source;
  h.index = e.index;
  h.metadata = e.metadata;
  return h;
}

/// The reader proper; the caller holds hdf5::library_lock() or is the isolated child.
Dataset read_hdf5_unlocked(const std::string& path, const LoadOptions& options) {
  hdf5::File file = hdf5::open_file(path);
  TRAJCAT_CHECK(hdf5::object_kind(file.get(), "data") == hdf5::ObjectKind::kGroup,
                "'{}': no /data group: not a robomimic/robosuite HDF5 file (expected "
                "/data/demo_N/actions)",
                path);
  hdf5::Group data = hdf5::open_group(file.get(), "data");
  FileInfo info = read_file_info(data.get());
  std::vector<std::string> demos = sorted_demos(data.get());
  TRAJCAT_CHECK(!demos.empty(), "'{}': /data holds no demo_N groups", path);
  options.episodes.check_within(static_cast<int64_t>(demos.size()), path);

  Dataset dataset;
  dataset.source = path;
  dataset.format = info.robosuite_layout ? "robosuite-hdf5" : "robomimic-hdf5";
  for (size_t i = 0; i < demos.size(); ++i) {
    if (!options.episodes.contains(static_cast<int64_t>(i))) continue;
    dataset.episodes.push_back(
        read_demo(data.get(), demos[i], static_cast<int64_t>(i), info, path, options));
  }
  return dataset;
}

/// Seconds the isolated reader gets: TRAJCAT_HDF5_TIMEOUT_S, else 60 s plus 1 s per 10 MB
/// (libhdf5 reads at hundreds of MB/s; some corrupt files make it loop forever).
double read_timeout_s(const std::string& path) {
  if (const char* env = std::getenv("TRAJCAT_HDF5_TIMEOUT_S")) {
    const double v = std::atof(env);
    if (v > 0) return v;
  }
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  return 60.0 + (ec ? 0.0 : static_cast<double>(size) / 10e6);
}

}  // namespace

Dataset read_hdf5_in_process(const std::string& path, const LoadOptions& options) {
  auto lock = hdf5::library_lock();
  return read_hdf5_unlocked(path, options);
}

Dataset read_hdf5(const std::string& path, const LoadOptions& options) {
  if (!isolation_enabled()) return read_hdf5_in_process(path, options);
  std::string bytes;
  {
    // No other thread may be inside libhdf5 (holding its global mutex) while we fork.
    auto lock = hdf5::library_lock();
    bytes = run_isolated([&] { return encode_dataset(read_hdf5_unlocked(path, options)); },
                         fmt::format("'{}'", path), "libhdf5", read_timeout_s(path));
  }
  return decode_dataset(bytes, fmt::format("'{}' (isolated HDF5 reader)", path));
}

struct RobomimicWriter::State {
  explicit State(const std::string& target) : path(target), out(target) {}
  std::string path;
  AtomicFile out;
  hdf5::File file;
  hdf5::Group data;
  Dataset headers;
  int64_t total_frames = 0;
  int64_t action_dim = 0;
  std::string first_where;
};

RobomimicWriter::RobomimicWriter(const std::string& path) {
  auto lock = hdf5::library_lock();
  try {
    state_ = std::make_unique<State>(path);
    state_->file = hdf5::create_file(state_->out.temp_path());
    state_->data = hdf5::create_group(state_->file.get(), "data");
  } catch (const Error& e) {
    state_.reset();
    fail("cannot write '{}': {}", path, e.what());
  }
}

RobomimicWriter::~RobomimicWriter() {
  if (!state_) return;
  auto lock = hdf5::library_lock();
  state_->data.reset();
  state_->file.reset();  // before AtomicFile removes the temporary file
}

void RobomimicWriter::add(const Episode& episode) {
  TRAJCAT_CHECK(state_ && state_->file.valid(), "RobomimicWriter: add() after commit()");
  State& s = *state_;
  auto lock = hdf5::library_lock();
  try {
    episode.validate(/*require_rate=*/false, /*check_finite=*/false);
    if (s.headers.episodes.empty()) {
      s.action_dim = episode.action_dim();
      s.first_where = episode.where();
    }
    TRAJCAT_CHECK(episode.action_dim() == s.action_dim,
                  "{}: action dimension {} differs from {} of {}", episode.where(),
                  episode.action_dim(), s.action_dim, s.first_where);
    write_demo(s.data.get(), episode, static_cast<int64_t>(s.headers.episodes.size()));
  } catch (const Error& e) {
    fail("cannot write '{}': {}", s.path, e.what());
  }
  s.headers.episodes.push_back(header_of(episode));
  s.total_frames += episode.num_frames();
}

void RobomimicWriter::commit() {
  TRAJCAT_CHECK(state_ && state_->file.valid(), "RobomimicWriter: commit() twice");
  State& s = *state_;
  TRAJCAT_CHECK(!s.headers.episodes.empty(), "cannot write '{}': the dataset has no episodes",
                s.path);
  {
    auto lock = hdf5::library_lock();
    try {
      write_data_attributes(s.data.get(), s.headers, s.total_frames);
      s.data.reset();
      hdf5::close_file(s.file, s.out.temp_path());
    } catch (const Error& e) {
      fail("cannot write '{}': {}", s.path, e.what());
    }
  }
  s.out.commit();
}

void write_robomimic_hdf5(const Dataset& dataset, const std::string& path) {
  TRAJCAT_CHECK(!dataset.episodes.empty(), "cannot write '{}': the dataset has no episodes", path);
  try {
    dataset.validate(/*require_rate=*/false, /*check_finite=*/false);
  } catch (const Error& e) {
    fail("cannot write '{}': {}", path, e.what());
  }
  RobomimicWriter writer(path);
  for (const Episode& e : dataset.episodes) writer.add(e);
  writer.commit();
}

}  // namespace trajcat::data
