// trajcat fit-codec: fits one action codec (codec/codec_fit.h) on dataset files and saves it,
// for `train-policy --repr fast|vq|codec --codec FILE`.

#include <memory>

#include <fmt/format.h>

#include "commands.h"
#include "flag_checks.h"
#include "list_flags.h"
#include "trajcat/codec/codec_fit.h"
#include "trajcat/core/output_guard.h"

namespace trajcat::cli {
namespace {

struct FitCodecArgs {
  std::string name;
  std::vector<std::string> data;
  std::vector<std::string> sets;
  codec::FitOptions fit;
  double window = 1.0;
  std::string out;
  bool overwrite = false;
};

}  // namespace

void add_fit_codec_command(CLI::App& app) {
  auto a = std::make_shared<FitCodecArgs>();
  CLI::App* cmd = app.add_subcommand(
      "fit-codec", "Fit one action codec (fast, vq, dct, bspline, raw) on datasets and save it");
  cmd->add_option("--codec", a->name, "codec name: raw, dct, bspline, fast, vq")->required();
  cmd->add_option("--data", a->data, "dataset files (any supported format)")->required();
  cmd->add_option("--set", a->sets, "codec option key=value, e.g. vocab_size=512 (repeatable)");
  cmd->add_option("--window", a->window, "chunk window in seconds")
      ->capture_default_str()
      ->check(seconds(kMinWindowS, kMaxWindowS));
  cmd->add_option("--steps", a->fit.steps, "optimizer steps of learned codecs (0 = default)")
      ->capture_default_str()
      ->check(count(0));
  cmd->add_option("--batch", a->fit.batch, "batch of learned codecs (0 = default)")
      ->capture_default_str()
      ->check(count(0));
  cmd->add_option("--seed", a->fit.seed, "seed of the fit")->capture_default_str();
  cmd->add_option("--threads", a->fit.threads, "CPU threads (0 or default: all cores)")
      ->check(threads());
  cmd->add_option("--out", a->out, "codec file to write (atomic, checksummed)")->required();
  cmd->add_flag("--quiet", a->fit.quiet, "no progress output");
  add_overwrite_flag(*cmd, a->overwrite);
  cmd->callback([a] {
    check_output({"--out", a->out, FileKind::kCheckpoint}, a->data, a->overwrite);
    auto codec = codec::fit_codec_on_files(a->name, parse_overrides(a->sets), a->data, a->fit,
                                           a->window, a->out);
    fmt::print("fitted {} on {} file(s) → {}\n", codec->label(), a->data.size(), a->out);
  });
}

}  // namespace trajcat::cli
