// trajcat convert IN OUT.hdf5: any supported format → robomimic HDF5 (fs recorded).
// trajcat resample IN OUT.hdf5 --fs F: the same, resampled to F Hz (DESIGN.md §4 rules).

#include <algorithm>
#include <cmath>
#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "commands.h"
#include "flag_checks.h"
#include "load_flags.h"
#include "trajcat/core/error.h"
#include "trajcat/core/message_text.h"
#include "trajcat/core/output_guard.h"
#include "trajcat/data/resample.h"
#include "trajcat/data/robomimic_hdf5.h"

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

/// --frames BEGIN:END parsed: {begin, end} with end −1 for "to the last frame"; {0, −1} when
/// empty (every frame).
std::pair<int64_t, int64_t> parse_frames(const std::string& frames) {
  if (frames.empty()) return {0, -1};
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
  return {begin, end};
}

/// What was written, for the closing line.
struct Written {
  size_t episodes = 0;
  int64_t frames = 0;
  int64_t action_dim = 0;
  std::vector<double> rates;

  void add(const data::Episode& e) {
    ++episodes;
    frames += e.num_frames();
    action_dim = e.action_dim();
    if (std::find(rates.begin(), rates.end(), e.fs) == rates.end()) rates.push_back(e.fs);
  }
};

/// Streams the input through `transform` (frames, resampling) into the output file, episode by
/// episode: the writer works while later data files are still decoding. Nothing is left at
/// `output` on an error.
Written convert_stream(const ConvertArgs& a,
                       const std::function<data::Episode(data::Episode&&)>& transform) {
  const auto [begin, end] = parse_frames(a.frames);
  // Opened at the first episode: an HDF5 source is read whole first, in a forked reader, which
  // then inherits no open output file.
  std::optional<data::RobomimicWriter> writer;
  Written written;
  a.load.stream(a.input, [&](data::Episode&& e) {
    if (!a.frames.empty()) e = data::slice_frames(e, begin, end);
    data::Episode out = transform(std::move(e));
    if (!writer) writer.emplace(a.output);
    writer->add(out);
    written.add(out);
  });
  TRAJCAT_CHECK(writer.has_value(), "'{}': no episodes to write", a.input);
  writer->commit();
  return written;
}

/// The output may be neither the input nor an existing file of another kind.
void check_paths(const ConvertArgs& a) {
  check_output({"output", a.output, FileKind::kHdf5}, {a.input}, a.overwrite);
  data::check_output_path(a.output);
}

void report(Written w, const std::string& output) {
  std::sort(w.rates.begin(), w.rates.end());
  std::string rates;
  for (double r : w.rates) rates += fmt::format("{}{:g} Hz", rates.empty() ? "" : ", ", r);
  fmt::print("wrote {} episodes, {} frames, action dim {}, {} → {}\n", w.episodes, w.frames,
             w.action_dim, rates, output);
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
    report(convert_stream(*args, [](data::Episode&& e) { return std::move(e); }), args->output);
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
    const double fs = args->target_fs;
    report(convert_stream(*args, [fs](data::Episode&& e) { return data::resample(e, fs); }),
           args->output);
  });
}

}  // namespace trajcat::cli
