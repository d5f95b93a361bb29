#include "trajcat/data/zarr_dataset.h"
#include "trajcat/core/message_text.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "data/array_rows.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/data/zarr_array.h"

namespace trajcat::data {
namespace {

// Rate from the root .zattrs key "fs", or 0 when the store records none.
double recorded_rate(const std::string& dir) {
  std::string path = dir + "/.zattrs";
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return 0.0;
  nlohmann::json attrs;
  try {
    attrs = nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    fail("'{}': invalid JSON: {}", path, describe_json_error(e));
  }
  if (!attrs.is_object() || !attrs.contains("fs")) return 0.0;
  const nlohmann::json& v = attrs.at("fs");
  TRAJCAT_CHECK(v.is_number() && std::isfinite(v.get<double>()) && v.get<double>() > 0,
                "'{}': fs must be a positive number of Hz, got {}", path, v.dump());
  return v.get<double>();
}

double resolve_rate(const std::string& dir, const LoadOptions& options) {
  double recorded = recorded_rate(dir);
  if (options.fs > 0) {
    TRAJCAT_CHECK(recorded == 0.0 || std::abs(recorded - options.fs) <= 1e-9 * recorded,
                  "'{}': {} {} Hz given but the store records fs {} Hz in .zattrs", dir,
                  options.rate_flag, options.fs, recorded);
    return options.fs;
  }
  if (recorded > 0) return recorded;
  TRAJCAT_CHECK(!options.require_rate, "'{}': zarr store records no control rate; pass {} <Hz>",
                dir, options.rate_flag);
  return 0.0;
}

// Array of shape [N, ...] as [N, prod(rest)] (rank 1 gives one column).
Array2f as_rows(ZarrArray<float>&& a, const std::string& where) {
  TRAJCAT_CHECK(!a.shape.empty(), "'{}': expected an array [N, ...], got a scalar", where);
  Array2f m;
  m.rows = a.shape[0];
  m.cols = 1;
  for (size_t d = 1; d < a.shape.size(); ++d) m.cols *= a.shape[d];
  m.values = std::move(a.values);
  return m;
}

std::vector<int64_t> read_episode_ends(const std::string& dir, int64_t num_steps,
                                       const std::string& action_where) {
  std::string where = dir + "/meta/episode_ends";
  TRAJCAT_CHECK(is_zarr_array(where),
                "'{}': missing meta/episode_ends/.zarray (not a diffusion-policy replay buffer)",
                dir);
  ZarrArray<int64_t> ends = read_zarr_array_i64(where);
  TRAJCAT_CHECK(ends.shape.size() == 1, "'{}': expected a 1-D array, got {} dimensions", where,
                ends.shape.size());
  TRAJCAT_CHECK(!ends.values.empty(), "'{}': no episodes (empty array)", where);
  int64_t previous = 0;
  for (size_t e = 0; e < ends.values.size(); ++e) {
    TRAJCAT_CHECK(ends.values[e] > previous,
                  "'{}': episode ends must be strictly increasing and positive, but episode {} "
                  "ends at {} after {}",
                  where, e, ends.values[e], previous);
    previous = ends.values[e];
  }
  TRAJCAT_CHECK(previous == num_steps, "'{}': last episode ends at step {}, but {} has {} steps",
                where, previous, action_where, num_steps);
  return ends.values;
}

/// A rank-4 array [N, H, W, C] (C in 1..4): camera frames, as diffusion policy stores PushT's
/// `img` (float32 values 0..255) or as bytes ('|u1').
bool is_image_array(const ZarrArrayMeta& meta) {
  return is_image_shape(meta.shape) && meta.dtype.kind != 'b';
}

/// Frames of an image array; float values must be whole numbers in 0..255 (the first that is
/// not is named).
ImageStream read_image_array(const std::string& where, const ZarrArrayMeta& meta) {
  ImageStream s;
  s.frames = meta.shape[0];
  s.height = meta.shape[1];
  s.width = meta.shape[2];
  s.channels = meta.shape[3];
  if (meta.dtype.kind == 'u' && meta.dtype.size == 1) {
    s.pixels = read_zarr_array_u8(where).values;
    return s;
  }
  const std::vector<float> values = read_zarr_array_f32(where).values;
  s.pixels.resize(values.size());
  for (size_t k = 0; k < values.size(); ++k) {
    const float v = values[k];
    TRAJCAT_CHECK(v >= 0.0f && v <= 255.0f && v == std::round(v),
                  "'{}': image value {} at element {} (frame {}) is not a pixel value 0..255",
                  where, v, k, static_cast<int64_t>(k) / std::max<int64_t>(1, s.frame_bytes()));
    s.pixels[k] = static_cast<uint8_t>(v);
  }
  return s;
}

struct Streams {
  std::map<std::string, Array2f> values;
  std::map<std::string, ImageStream> images;
};

// Every data/* array except the actions whose first dimension is N: [N, H, W, C] arrays as
// image streams (when load_images), the others as [N, k] float32. Arrays of another length
// (not per-step data) and nested groups are skipped.
Streams read_observations(const std::string& dir, const std::string& action_key, int64_t n,
                          bool load_images) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir + "/data", ec)) {
    std::string name = entry.path().filename().string();
    if (name != action_key && is_zarr_array(entry.path().string())) names.push_back(name);
  }
  TRAJCAT_CHECK(!ec, "'{}/data': cannot list: {}", dir, ec.message());
  Streams streams;
  for (const std::string& name : names) {
    std::string where = dir + "/data/" + name;
    ZarrArrayMeta meta = read_zarray_meta(where);
    if (meta.shape.empty() || meta.shape[0] != n) continue;
    if (is_image_array(meta)) {
      if (load_images) streams.images[name] = read_image_array(where, meta);
      continue;
    }
    streams.values[name] = as_rows(read_zarr_array_f32(where), where);
  }
  return streams;
}

}  // namespace

Dataset read_zarr(const std::string& dir, const LoadOptions& options) {
  std::error_code ec;
  TRAJCAT_CHECK(std::filesystem::is_directory(dir, ec), "'{}' is not a zarr directory", dir);
  const double fs = resolve_rate(dir, options);
  const std::string action_key = options.action_key.empty() ? "action" : options.action_key;
  const std::string action_where = dir + "/data/" + action_key;
  TRAJCAT_CHECK(is_zarr_array(action_where), "'{}': no action array data/{} (missing .zarray)", dir,
                action_key);
  Array2f actions = as_rows(read_zarr_array_f32(action_where), action_where);
  std::vector<int64_t> ends = read_episode_ends(dir, actions.rows, action_where);
  const auto num_episodes = static_cast<int64_t>(ends.size());
  options.episodes.check_within(num_episodes, dir);

  Streams streams;
  if (options.load_observations) {
    streams = read_observations(dir, action_key, actions.rows, options.load_images);
  }

  Dataset ds;
  ds.format = "zarr";
  ds.source = dir;
  for (int64_t e = 0; e < num_episodes; ++e) {
    if (!options.episodes.contains(e)) continue;
    const int64_t begin = e == 0 ? 0 : ends[static_cast<size_t>(e - 1)];
    const int64_t end = ends[static_cast<size_t>(e)];
    Episode ep;
    ep.actions = detail::slice_rows(actions, begin, end);
    for (const auto& [name, stream] : streams.values)
      ep.observations[name] = detail::slice_rows(stream, begin, end);
    for (const auto& [name, stream] : streams.images)
      ep.images[name] = slice_frames(stream, begin, end);
    ep.fs = fs;
    ep.source = dir;
    ep.index = e;
    ds.episodes.push_back(std::move(ep));
  }
  return ds;
}

}  // namespace trajcat::data
