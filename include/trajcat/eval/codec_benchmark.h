#pragma once
/// Codec benchmark (`trajcat bench-codecs`): every action representation behind the ActionCodec
/// interface (raw, dct, bspline, fast, vq, cat), swept over its size knob, on the same data,
/// compared on code size against reconstruction error and speed (DESIGN.md §7).
///
///   eval::BenchmarkDataset ds{"g1", train, test};          // episodes at their native rates
///   eval::BenchmarkOptions o;
///   o.rates = {10, 30};
///   o.codecs = eval::default_sweep("dct");                  // dct M = 2, 4, 8, 12, 16
///   o.out_dir = "out/bench";
///   eval::BenchmarkResult r = eval::run_codec_benchmark({ds}, o);
///
/// Per dataset:
/// - Training set: every training episode resampled (data::resample) to every rate in `rates`;
///   the union is one mixed-rate set, as CAT is trained. Each variant is fitted once on a
///   data::ChunkSampler over it (ChunkSpec{window_s}, seed from `fit`), with `fit` as budget.
/// - Normalization for the error: one data::Normalizer (quantile, q01/q99) fitted on that
///   training set, independent of the codecs (each codec keeps its own internal normalization).
/// - Test windows at rate fs: every test episode resampled to fs; in each, the full windows of
///   N = round(fs · window_s) steps starting at 0, N/2, 2·(N/2), … (stride max(1, N/2), as
///   eval-recon's validation); an episode shorter than N gives its one padded window, compared on
///   its real steps only. With max_test_windows > 0, that many windows evenly spaced over the
///   list are kept.
/// - Metrics over the real steps of every test window (chunk encoded at fs, decoded at fs to N
///   steps):
///     nmse    = mean over steps and dimensions of (n_d(x̂) − n_d(x))² = ((x̂ − x) · 2 /
///               (high_d − low_d))², against the recorded actions, with the normalizer's
///               affine map n_d(x) = 2 (x − low_d) / (high_d − low_d) − 1 and no clip
///               (dimensions it treats as constant: n_d = 0): the headline figure, so values
///               beyond the training range count in full. eval-recon's nmse
///               (codec/recon_eval.h) has the same form with the checkpoint's own normalizer
///               (over per-second values for per-second delta units), so the two agree only on
///               data without delta dimensions.
///     nmse_clipped = the same against clip(n_d(x), −1, 1) (the decoded value is not clipped):
///               the figure reported before normalization stopped clipping, kept as a column.
///     mae, max_abs: mean and largest |x̂ − x| in the data's own units.
///     size_per_chunk: mean numbers (continuous) or tokens (discrete) per code over the test
///               windows; size_per_s = size_per_chunk / (N / fs), per second of motion.
///     encode_ms, decode_ms: wall-clock milliseconds per call at batch 1, the median of
///               `timing_repeats` samples (each sample averages enough calls to last ≥ 0.5 ms),
///               after warm-up calls, cycling over up to 8 test windows.
///
/// Outputs in out_dir (all written atomically): results.csv, results.md, results.json, rd.png
/// (NMSE against size per second, log axes, one panel per dataset and rate, one line per codec;
/// NMSE below 1e-7 drawn at 1e-7),
/// codecs/<label>.codec (codecs/<dataset>/<label>.codec with several datasets) beside a
/// <label>.json describing the fit, and bench.log (appended: what was run, fitted, reused).
/// Learned codecs get codecs/<label>.work as FitOptions::work_dir unless `fit` names one (removed
/// after the fit when left empty). <label> is ActionCodec::label() with characters other than
/// letters, digits and . _ = - replaced by '_' ("bspline p=3 M=8" → bspline_p=3_M=8).
/// Resume: a codec file whose .json matches the current fit (codec, options, training data
/// fingerprint, rates, window, budget) is loaded instead of refitted; one that does not match is
/// an error naming the file (remove it or choose another out_dir).
///
/// Errors: a variant whose options make_codec() rejects fails the run before any fitting; a fit,
/// encode or decode that throws trajcat::Error is recorded in that row's `error` (the run goes
/// on; tables show "failed"). A plot that cannot be drawn (gnuplot missing) leaves plot_error
/// set and the other outputs in place.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trajcat/codec/action_codec.h"
#include "trajcat/data/episode.h"

namespace trajcat::eval {

/// One codec configuration: registry name + make_codec options; `knob` names the swept option
/// ("" when nothing is swept, e.g. raw).
struct CodecVariant {
  std::string name;
  nlohmann::json options = nlohmann::json::object();
  std::string knob;
  /// A codec file already fitted (ActionCodec::save, or a CAT tokenizer checkpoint trained with
  /// a larger budget): loaded and measured, never fitted; name is ignored, options (when not
  /// empty) are set as the loaded codec's inference options (ActionCodec::set_inference_options,
  /// e.g. {"refine_steps": 20} for cat), and its label gets " (file)" appended.
  std::string file;
  /// "control_points=8", or "" without a knob.
  std::string knob_text() const;
};

/// Default sweep of a codec: cat num_latents {2,4,6,8}; fast scale {2,5,10,20,50}; bspline
/// control_points {4,6,8,12,16}; vq quantizers {1,2,4,8}; dct coefficients {2,4,8,12,16}; raw:
/// one variant. Throws trajcat::Error for another name.
std::vector<CodecVariant> default_sweep(const std::string& codec);

/// Parses "name[:key=v1,v2,...][:key=value]...": the one key with several values is the knob
/// (one variant per value, in order), keys with one value are fixed options for every variant.
/// Values are JSON when they parse as JSON (numbers, true/false), else strings.
/// "bspline:control_points=4,8" → 2 variants; "cat:num_latents=2,4:preset=tiny"; "raw".
/// Throws trajcat::Error on malformed text or two keys with several values.
std::vector<CodecVariant> parse_sweep(const std::string& text);

/// A dataset to benchmark: episodes at their native rates.
struct BenchmarkDataset {
  std::string name;     ///< short label used in tables and file names
  data::Dataset train;  ///< fitting episodes
  data::Dataset test;   ///< held-out episodes
};

struct BenchmarkOptions {
  std::vector<double> rates;         ///< Hz; training union and evaluation rates
  std::vector<CodecVariant> codecs;  ///< in presentation order
  double window_s = 1.0;             ///< chunk window (seconds)
  codec::FitOptions fit;             ///< steps / batch / seed / threads / max_chunks
  int64_t max_test_windows = 0;      ///< per dataset and rate; 0 = all
  int timing_repeats = 21;           ///< timing samples per codec and rate (median)
  std::string out_dir;               ///< created when missing
  bool plot = true;                  ///< write rd.png
  bool quiet = false;                ///< no progress or log lines on the terminal
  nlohmann::json run_info;           ///< recorded in results.json and bench.log (e.g. the argv)
  /// How variants are created and saved codecs loaded; empty = codec::make_codec /
  /// codec::load_codec (the registry). Lets callers benchmark codecs of their own.
  std::function<std::unique_ptr<codec::ActionCodec>(const std::string& name,
                                                    const nlohmann::json& options)>
      make_codec;
  std::function<std::unique_ptr<codec::ActionCodec>(const std::string& path)> load_codec;
};

/// One codec variant on one dataset at one rate.
struct BenchmarkRow {
  std::string dataset;
  double fs = 0.0;    ///< Hz
  int64_t steps = 0;  ///< N
  std::string codec;  ///< registry name
  std::string label;  ///< ActionCodec::label()
  std::string knob;   ///< CodecVariant::knob_text()
  nlohmann::json options;
  bool discrete = false;
  int64_t chunks = 0;           ///< test windows evaluated
  int64_t values = 0;           ///< real steps × D compared
  double size_per_chunk = 0.0;  ///< measured mean over the test windows
  double nominal_size = 0.0;    ///< ActionCodec::code_size(fs, N)
  double size_per_s = 0.0;
  double nmse = 0.0;                ///< against the recorded actions (see the file comment)
  double nmse_clipped = 0.0;        ///< against the clipped normalized actions
  double mae = 0.0, max_abs = 0.0;  ///< data units
  double encode_ms = 0.0, decode_ms = 0.0;
  double fit_s = 0.0;   ///< wall seconds fitting (0 when reused)
  bool reused = false;  ///< loaded from codecs/ instead of fitted
  std::string error;    ///< non-empty: this row failed (metrics are not valid)

  nlohmann::json to_json() const;
};

struct BenchmarkResult {
  std::vector<BenchmarkRow> rows;  ///< dataset, then rate (as given), then codec order
  std::string plot_error;          ///< why rd.png was not written ("" = written or not asked)
};

/// Runs the benchmark (see the file comment). Throws trajcat::Error when there is no dataset,
/// rate or codec, a rate is not positive and finite, a dataset has no training or test episode,
/// train and test action dimensions differ, a variant is rejected by make_codec(), or an output
/// cannot be written.
BenchmarkResult run_codec_benchmark(const std::vector<BenchmarkDataset>& datasets,
                                    const BenchmarkOptions& options);

/// Writes results.json (config, datasets, rows), results.csv, results.md and, with
/// options.plot, rd.png into options.out_dir (atomically). Returns why rd.png was not written
/// ("" when it was or was not asked for); throws trajcat::Error when another output cannot be.
std::string write_benchmark_report(const std::vector<BenchmarkDataset>& datasets,
                                   const BenchmarkOptions& options,
                                   const std::vector<BenchmarkRow>& rows);

/// Markdown table of `rows` (dataset, rate, codec, knob, size/chunk, size/s, NMSE, MAE, max,
/// encode ms, decode ms), as results.md holds it.
std::string benchmark_markdown(const std::vector<BenchmarkRow>& rows);
/// CSV with a header row, every BenchmarkRow field but options.
std::string benchmark_csv(const std::vector<BenchmarkRow>& rows);

}  // namespace trajcat::eval
