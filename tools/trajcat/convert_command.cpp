// trajcat convert IN OUT.hdf5: any supported format → robomimic HDF5 (fs recorded).
// trajcat resample IN OUT.hdf5 --fs F: the same, resampled to F Hz (DESIGN.md §4 rules).

#include <cmath>
#include <exception>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "commands.h"
#include "flag_checks.h"
#include "load_flags.h"
#include "trajcat/core/error.h"
#include "trajcat/core/message_text.h"
#include "trajcat/core/output_guard.h"
#include "trajcat/data/resample.h"

namespace trajcat::cli {
namespace {

struct ConvertArgs {
  std::string input;
  std::string output;
  LoadFlags load;
  double target_fs = 0.0;
  std::string frames;  ///< "BEGIN:END" or "BEGIN:" (empty: every frame)
  bool overwrite = false;
};

/// --frames BEGIN:END keeps frames [BEGIN, END) of every episode (END empty: to its last), e.g.
/// to split one long demonstration into a training part and a held-out part.
void add_frames_option(CLI::App& cmd, std::string& frames) {
  cmd.add_option("--frames", frames,
                 "keep frames BEGIN:END of every episode, END exclusive, e.g. 0:174 or 174: "
                 "(default all)");
}

data::Dataset select_frames(data::Dataset ds, const std::string& frames) {
  if (frames.empty()) return ds;
  const size_t colon = frames.find(':');
  int64_t begin = 0;
  int64_t end = -1;
  size_t used = 0;
  bool ok = colon != std::string::npos && colon > 0;
  try {
    if (ok) begin = std::stoll(frames.substr(0, colon), &used);
    ok = ok && used == colon;
    if (ok && colon + 1 < frames.size()) {
      end = std::stoll(frames.substr(colon + 1), &used);
      ok = used == frames.size() - colon - 1 && end > begin;
    }
  } catch (const std::exception&) {
    ok = false;
  }
  TRAJCAT_CHECK(ok && begin >= 0,
                "--frames {}: expected BEGIN:END or BEGIN: with 0 <= BEGIN < END (frame indices)",
                printable(frames));
  for (data::Episode& e : ds.episodes) e = data::slice_frames(e, begin, end);
  return ds;
}

/// The output may be neither the input nor an existing file of another kind.
void check_paths(const ConvertArgs& a) {
  check_output({"output", a.output, FileKind::kHdf5}, {a.input}, a.overwrite);
  data::check_output_path(a.output);
}

void report(const data::Dataset& ds, const std::string& output) {
  std::string rates;
  for (double r : ds.rates()) rates += fmt::format("{}{:g} Hz", rates.empty() ? "" : ", ", r);
  fmt::print("wrote {} episodes, {} frames, action dim {}, {} → {}\n", ds.episodes.size(),
             ds.num_frames(), ds.action_dim(), rates, output);
}

}  // namespace

void add_convert_command(CLI::App& app) {
  auto args = std::make_shared<ConvertArgs>();
  CLI::App* cmd = app.add_subcommand("convert", "Convert any supported dataset to robomimic HDF5");
  cmd->add_option("input", args->input, "dataset: LeRobot dir, zarr dir, .hdf5 or .csv")
      ->required();
  cmd->add_option("output", args->output, "output .hdf5 (robomimic layout, written atomically)")
      ->required();
  args->load.add_to(*cmd);
  add_frames_option(*cmd, args->frames);
  add_overwrite_flag(*cmd, args->overwrite);
  cmd->callback([args] {
    check_paths(*args);
    data::Dataset ds = select_frames(args->load.load(args->input), args->frames);
    data::save_dataset(ds, args->output);
    report(ds, args->output);
  });
}

void add_resample_command(CLI::App& app) {
  auto args = std::make_shared<ConvertArgs>();
  CLI::App* cmd = app.add_subcommand(
      "resample", "Resample a dataset to another control rate and write robomimic HDF5");
  cmd->add_option("input", args->input, "dataset: LeRobot dir, zarr dir, .hdf5 or .csv")
      ->required();
  cmd->add_option("output", args->output, "output .hdf5 (robomimic layout, written atomically)")
      ->required();
  cmd->add_option("--fs", args->target_fs, "target control rate in Hz (0.1 to 10000)")
      ->required()
      ->check(rate_hz());
  args->load.add_to(*cmd, "--input-fs");
  add_frames_option(*cmd, args->frames);
  add_overwrite_flag(*cmd, args->overwrite);
  cmd->callback([args] {
    TRAJCAT_CHECK(std::isfinite(args->target_fs) && args->target_fs > 0,
                  "--fs {}: the target rate must be a positive number of Hz", args->target_fs);
    check_paths(*args);
    data::Dataset ds =
        data::resample(select_frames(args->load.load(args->input), args->frames), args->target_fs);
    data::save_dataset(ds, args->output);
    report(ds, args->output);
  });
}

}  // namespace trajcat::cli
