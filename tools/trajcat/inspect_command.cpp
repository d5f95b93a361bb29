// trajcat inspect PATH: what a dataset holds (format, episodes, frames, rates, per-dimension
// action statistics, non-finite values), as a table or --json.

#include <cstdio>
#include <iostream>
#include <memory>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "load_flags.h"
#include "trajcat/core/error.h"
#include "trajcat/data/statistics.h"

namespace trajcat::cli {
namespace {

struct InspectArgs {
  std::string path;
  LoadFlags load;
  bool json = false;
};

std::string rates_text(const std::vector<double>& rates) {
  std::string out;
  for (double r : rates) {
    if (!out.empty()) out += ", ";
    out += r == 0.0 ? std::string("unknown (pass --fs)") : fmt::format("{:g} Hz", r);
  }
  return out;
}

/// "uniform (step t at t / fs)" or the jitter of the timestamped episodes.
std::string timestamps_text(const data::DatasetStats& s) {
  if (s.timestamped_episodes == 0) return "uniform (step t at t / fs)";
  return fmt::format(
      "irregular in {} of {} episodes: steps {:.4g}–{:.4g} ms (median {:.4g} ms); rate is "
      "nominal",
      s.timestamped_episodes, s.episodes, s.min_step_s * 1e3, s.max_step_s * 1e3,
      s.median_step_s * 1e3);
}

nlohmann::json to_json(const std::string& path, const data::DatasetStats& s) {
  nlohmann::json j;
  j["path"] = path;
  j["format"] = s.format;
  j["episodes"] = s.episodes;
  j["frames"] = s.frames;
  j["episode_frames"] = {{"min", s.min_episode_frames}, {"max", s.max_episode_frames}};
  j["rates_hz"] = s.rates;
  j["duration_s"] = s.total_duration_s;
  j["action_dim"] = s.action_dim;
  j["timestamps"] = {{"irregular_episodes", s.timestamped_episodes},
                     {"min_step_s", s.min_step_s},
                     {"max_step_s", s.max_step_s},
                     {"median_step_s", s.median_step_s}};
  j["nonfinite"] = s.nonfinite;
  if (!s.first_nonfinite.empty()) j["first_nonfinite"] = s.first_nonfinite;
  nlohmann::json obs = nlohmann::json::object();
  for (const auto& [name, width] : s.observations) obs[name] = width;
  j["observations"] = obs;
  nlohmann::json images = nlohmann::json::object();
  for (size_t i = 0; i < s.images.size(); ++i) {
    images[s.images[i].first] = {{"shape", s.images[i].second}, {"mean", s.image_mean[i]}};
  }
  j["images"] = images;
  nlohmann::json dims = nlohmann::json::array();
  for (size_t d = 0; d < s.action.size(); ++d) {
    const auto& a = s.action[d];
    dims.push_back({{"index", d},
                    {"name", d < s.action_names.size() ? s.action_names[d] : ""},
                    {"kind", s.action_kinds[d]},
                    {"min", a.min},
                    {"max", a.max},
                    {"mean", a.mean},
                    {"std", a.std},
                    {"nonfinite", a.nonfinite}});
  }
  j["action"] = dims;
  return j;
}

void print_table(const std::string& path, const data::DatasetStats& s) {
  fmt::print("path:         {}\n", path);
  fmt::print("format:       {}\n", s.format);
  fmt::print("episodes:     {}\n", s.episodes);
  fmt::print("frames:       {} (per episode {}–{})\n", s.frames, s.min_episode_frames,
             s.max_episode_frames);
  fmt::print("rate:         {}\n", rates_text(s.rates));
  if (s.total_duration_s > 0) fmt::print("duration:     {:.1f} s\n", s.total_duration_s);
  fmt::print("timestamps:   {}\n", timestamps_text(s));
  fmt::print("action dim:   {}\n", s.action_dim);
  std::string obs;
  for (const auto& [name, width] : s.observations) {
    obs += fmt::format("{}{} [{}]", obs.empty() ? "" : ", ", name, width);
  }
  fmt::print("observations: {}\n", obs.empty() ? "none" : obs);
  std::string images;
  for (size_t i = 0; i < s.images.size(); ++i) {
    const auto& shape = s.images[i].second;
    images += fmt::format("{}{} [{}×{}×{}, mean {:.1f}]", images.empty() ? "" : ", ",
                          s.images[i].first, shape[0], shape[1], shape[2], s.image_mean[i]);
  }
  fmt::print("images:       {}\n", images.empty() ? "none" : images);
  fmt::print("nonfinite:    {}{}\n", s.nonfinite,
             s.first_nonfinite.empty() ? "" : " (first: " + s.first_nonfinite + ")");
  fmt::print("\n{:>4}  {:<26} {:<8} {:>12} {:>12} {:>12} {:>12} {:>9}\n", "dim", "name", "kind",
             "min", "max", "mean", "std", "nonfinite");
  for (size_t d = 0; d < s.action.size(); ++d) {
    const auto& a = s.action[d];
    fmt::print("{:>4}  {:<26} {:<8} {:>12.6g} {:>12.6g} {:>12.6g} {:>12.6g} {:>9}\n", d,
               d < s.action_names.size() ? s.action_names[d] : "", s.action_kinds[d], a.min, a.max,
               a.mean, a.std, a.nonfinite);
  }
}

}  // namespace

void add_inspect_command(CLI::App& app) {
  auto args = std::make_shared<InspectArgs>();
  CLI::App* cmd = app.add_subcommand(
      "inspect", "Show a dataset's format, episodes, frames, rate and action statistics");
  cmd->add_option("path", args->path, "dataset: LeRobot dir, zarr dir, .hdf5 or .csv")->required();
  args->load.add_to(*cmd);
  cmd->add_flag("--json", args->json, "machine-readable output on stdout");
  cmd->callback([args] {
    data::Dataset ds = args->load.load(args->path, /*require_rate=*/false,
                                       /*check_finite=*/false);
    data::DatasetStats stats = data::compute_stats(ds);
    if (args->json) {
      std::cout << to_json(args->path, stats).dump(2) << "\n";
    } else {
      print_table(args->path, stats);
    }
    std::fflush(stdout);
    // The report is complete; non-finite actions still make the data unusable, so say where
    // and exit non-zero like every other command would on them.
    TRAJCAT_CHECK(stats.nonfinite == 0, "{} non-finite action values; first at {}", stats.nonfinite,
                  stats.first_nonfinite);
  });
}

}  // namespace trajcat::cli
