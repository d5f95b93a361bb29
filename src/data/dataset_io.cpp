#include "trajcat/data/dataset_io.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include "trajcat/core/error.h"
#include "trajcat/data/csv_dataset.h"
#include "trajcat/data/lerobot.h"
#include "trajcat/data/robomimic_hdf5.h"
#include "trajcat/data/zarr_dataset.h"

namespace fs = std::filesystem;

namespace trajcat::data {
namespace {

std::string lower_extension(const fs::path& p) {
  std::string ext = p.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

bool has_hdf5_signature(const std::string& path) {
  static const char kSignature[8] = {'\x89', 'H', 'D', 'F', '\r', '\n', '\x1a', '\n'};
  std::ifstream f(path, std::ios::binary);
  char head[8] = {};
  f.read(head, 8);
  return f.gcount() == 8 && std::memcmp(head, kSignature, 8) == 0;
}

}  // namespace

const char* to_string(Format format) {
  switch (format) {
    case Format::kLeRobot:
      return "lerobot";
    case Format::kZarr:
      return "zarr";
    case Format::kHdf5:
      return "hdf5";
    case Format::kCsv:
      return "csv";
  }
  return "unknown";
}

Format detect_format(const std::string& path) {
  std::error_code ec;
  fs::path p(path);
  if (!fs::exists(p, ec)) fail("'{}' does not exist", path);
  if (fs::is_directory(p, ec)) {
    if (fs::exists(p / "meta" / "info.json", ec)) return Format::kLeRobot;
    if (fs::exists(p / ".zgroup", ec) || fs::exists(p / ".zarray", ec) ||
        lower_extension(p) == ".zarr") {
      return Format::kZarr;
    }
    fail(
        "'{}': unknown dataset format: a directory without meta/info.json (LeRobot) or "
        ".zgroup (zarr)",
        path);
  }
  std::string ext = lower_extension(p);
  if (ext == ".hdf5" || ext == ".h5" || has_hdf5_signature(path)) return Format::kHdf5;
  if (ext == ".csv") return Format::kCsv;
  fail("'{}': unknown dataset format (expected a LeRobot or zarr directory, .hdf5/.h5 or .csv)",
       path);
}

Dataset load_dataset(const std::string& path, const LoadOptions& options) {
  TRAJCAT_CHECK(options.fs == 0.0 || (std::isfinite(options.fs) && options.fs > 0),
                "impossible rate {} Hz: a rate must be a positive number", options.fs);
  Dataset ds;
  switch (detect_format(path)) {
    case Format::kLeRobot:
      ds = read_lerobot(path, options);
      break;
    case Format::kZarr:
      ds = read_zarr(path, options);
      break;
    case Format::kHdf5:
      ds = read_hdf5(path, options);
      break;
    case Format::kCsv:
      ds = read_csv(path, options);
      break;
  }
  if (ds.source.empty()) ds.source = path;
  ds.validate(options.require_rate, options.check_finite);
  return ds;
}

Dataset stream_dataset(const std::string& path, const LoadOptions& options,
                       const EpisodeSink& sink) {
  if (detect_format(path) != Format::kLeRobot) {
    Dataset ds = load_dataset(path, options);
    std::vector<Episode> episodes = std::move(ds.episodes);
    ds.episodes.clear();
    for (Episode& e : episodes) sink(std::move(e));
    return ds;
  }
  TRAJCAT_CHECK(options.fs == 0.0 || (std::isfinite(options.fs) && options.fs > 0),
                "impossible rate {} Hz: a rate must be a positive number", options.fs);
  size_t count = 0;
  int64_t action_dim = 0;
  std::string first;
  Dataset ds = read_lerobot_each(path, options, [&](Episode&& e) {
    e.validate(options.require_rate, options.check_finite);
    if (count++ == 0) {
      action_dim = e.action_dim();
      first = e.where();
    }
    TRAJCAT_CHECK(e.action_dim() == action_dim, "{}: action dimension {} differs from {} of {}",
                  e.where(), e.action_dim(), action_dim, first);
    sink(std::move(e));
  });
  if (ds.source.empty()) ds.source = path;
  TRAJCAT_CHECK(count > 0, "{}: dataset has no episodes", ds.source);
  return ds;
}

void check_output_path(const std::string& path) {
  std::string ext = lower_extension(fs::path(path));
  TRAJCAT_CHECK(ext == ".hdf5" || ext == ".h5",
                "cannot write '{}': output must be robomimic HDF5 (.hdf5 or .h5)", path);
  fs::path parent = fs::path(path).parent_path();
  std::error_code ec;
  TRAJCAT_CHECK(parent.empty() || fs::is_directory(parent, ec),
                "cannot write '{}': directory '{}' does not exist", path, parent.string());
  TRAJCAT_CHECK(!fs::is_directory(path, ec), "cannot write '{}': it is a directory", path);
}

void save_dataset(const Dataset& dataset, const std::string& path) {
  check_output_path(path);
  dataset.validate();
  write_robomimic_hdf5(dataset, path);
}

}  // namespace trajcat::data
