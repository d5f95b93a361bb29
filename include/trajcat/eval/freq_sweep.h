#pragma once
/// The frequency experiment (`trajcat experiment freq-sweep`), the paper's RoboTwin protocol on
/// trajcat's suite (hypotheses H1/H2): for every task and control rate, collect expert
/// demonstrations; train ONE CAT tokenizer on the union of every task and rate (and fit one
/// FAST / VQ codec the same way when those methods run); for every task and rate train one
/// policy per method and training seed ("cat": CAT latents, "raw": normalized action chunks,
/// both by flow matching; "fast" / "vq": the discrete codec's tokens by the autoregressive
/// head) with the same backbone, steps and batch; evaluate each at its rate in closed loop; and
/// write a table shaped like the paper's Table 3 (task × rate × method, averages per rate and
/// per task), a CSV, a PNG plot of success against rate, and a log of every stage as the
/// equivalent trajcat command.
///
/// Layout of `out`:
///   demos/<task>-<fs>hz.hdf5          expert demonstrations (seeds seed, seed+1, ...)
///   cat.ckpt                          the shared tokenizer (+ cat.metrics.jsonl)
///   fast.codec, vq.codec              the shared discrete codecs (methods fast, vq)
///   policies/<task>-<fs>hz-<method>-seed<k>.ckpt (+ .metrics.jsonl), k = seed, seed + 1, ...
///   eval/<task>-<fs>hz-<method>-seed<k>.json  closed-loop reports; every policy is evaluated on
///                                     the same episode seeds 10000 + seed, 10000 + seed + 1, ...
///   table.md, results.csv (one row per seed), summary.csv (mean over seeds, bootstrap
///   interval), success.png, sweep.json, commands.log
/// Training seeds change the policy's initialization, batches and noise; the demonstrations
/// and the tokenizer are the same for every seed (made with `seed`).
/// It resumes: a stage whose output exists and is complete is skipped (a partly trained
/// checkpoint is resumed); the report is rebuilt from whatever evaluations exist.
#include <cstdint>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "trajcat/eval/sweep_statistics.h"

namespace trajcat::codec {
struct CatTrainOptions;  // codec/cat_trainer.h
}

namespace trajcat::eval {

struct ClosedLoopReport;  // eval/closed_loop.h

struct FreqSweepOptions {
  std::vector<std::string> tasks = {"lift", "stack", "peg-insert"};
  std::vector<double> rates = {10, 16.7, 25, 50};
  std::vector<std::string> methods = {"cat", "raw"};
  int demos = 50;        ///< demonstrations per task and rate
  int episodes = 50;     ///< evaluation episodes per policy
  int train_seeds = 1;   ///< policies per (task, rate, method), training seeds seed, seed + 1, ...
  int bootstrap = 2000;  ///< bootstrap resamples of the report's intervals (sweep_statistics.h)
  std::string out;
  uint64_t seed = 0;
  // The shared tokenizer: train-tokenizer's default recipe with this preset and budget.
  std::string cat_preset = "small";
  int64_t cat_steps = 10000;
  int64_t cat_batch = 64;
  double cat_lr = 1e-3;
  /// CatConfig fields set on the tokenizer over the recipe, e.g. {"num_latents": 2}
  /// (`experiment ablate`); empty = none.
  nlohmann::json cat_overrides = nlohmann::json::object();
  /// The tokenizer's delta units (CatTrainOptions::delta_units): "second" or "step"; a sweep
  /// directory whose settings.json has no such key was made in "step" (the default until
  /// 2026-12-23).
  std::string cat_delta_units = "second";
  /// How the tokenizer this sweep trains weights its files (CatTrainOptions::balance): "none"
  /// (every window alike, so a task or rate with more frames gets more) or "files" (every
  /// task-and-rate file an equal share). A sweep directory whose settings.json has no such key
  /// was made with "none". Not with cat_tokenizer (that file was trained elsewhere).
  std::string cat_balance = "none";
  /// A trained tokenizer file (train-tokenizer) every cat cell uses instead of one trained on
  /// this sweep's demonstrations: the protocol's one tokenizer on every task and rate when the
  /// tasks run as separate sweeps (their own demonstrations and policy budgets), e.g. trained on
  /// all of those sweeps' demos/. Empty = train one (cat_preset, cat_steps, ...; those options
  /// are then unused). Recorded in settings.json with the SHA-256 of what it computes
  /// (codec/cat_tokenizer_digest.h): a sweep directory keeps the tokenizer it was made with, a
  /// different one at the same path is refused, the same one trained again is not.
  std::string cat_tokenizer;
  /// The shared VQ codec's optimizer steps (0 = the codec's default); FAST and VQ otherwise
  /// use their default options.
  int64_t vq_steps = 0;
  // Every policy (identical for every method).
  std::string policy_preset = "small";
  int64_t policy_steps = 2000;
  int64_t policy_batch = 64;
  double policy_lr = 3e-4;
  int threads = 0;  ///< 0 = all cores (per job when jobs > 1: 1)
  /// Cells (policy training + evaluation) run on this many threads at once, each with one
  /// libtorch thread; results do not depend on it.
  int jobs = 1;
  /// Where the tokenizer and the policies train and the policies run in closed loop: "cpu",
  /// "cuda" or "cuda:N" (nn/device.h; the FAST / VQ fits stay on the CPU). Not in
  /// settings.json: a sweep may resume on another device.
  std::string device = "cpu";
  bool quiet = false;
  /// Throws trajcat::Error naming the option on impossible values (a device this libtorch
  /// cannot use included).
  void validate() const;
  nlohmann::json to_json() const;
};

/// " --device D" for a device other than the CPU, "" for the CPU: what the logged commands add.
std::string device_flag(const std::string& device);

/// One policy: a (task, rate, method) and its training seed.
struct SweepCell {
  std::string task;
  double fs = 0;
  std::string method;
  uint64_t train_seed = 0;
  bool evaluated = false;
  int64_t successes = 0;
  int64_t episodes = 0;
  double success_rate = 0;
  double ci_low = 0, ci_high = 0;
  double mean_time_to_success_s = 0;  ///< NaN when no success
  /// Policy training time (s). A cell this run did not train (its policy or evaluation was on
  /// disk) keeps the figure the out directory's previous sweep.json recorded, else 0.
  double train_wall_s = 0;
  std::vector<uint8_t> episode_success;     ///< 1/0 per evaluation episode, in seed order
  std::map<std::string, int64_t> failures;  ///< failure type → episodes
};

struct FreqSweepResult {
  std::vector<SweepCell> cells;
  SweepStatistics statistics;
  std::string table_path, csv_path, summary_path, plot_path, log_path;
};

/// The whole experiment: the five stages below in order (validate, demos, tokenizer, cells,
/// report). Throws trajcat::Error on bad options or a failed stage (cells: every failure named).
FreqSweepResult run_freq_sweep(const FreqSweepOptions& options);

// ---- The stages, for experiments that compose them differently -----------------------------

/// commands.log: every stage as the equivalent trajcat command, one timestamped line each
/// (appended), echoed on the console unless quiet. Thread-safe.
class SweepLog {
 public:
  /// Opens `path` for appending; throws trajcat::Error naming it when it cannot.
  SweepLog(const std::string& path, bool quiet);
  /// Logs `command` and prints it: the stage runs now.
  void run(const std::string& command);
  /// Logs "skip (done): <command>": the stage's output is already complete.
  void skip(const std::string& command);
  /// Logs a line without printing it.
  void record(const std::string& line);
  /// Prints a line without logging it.
  void note(const std::string& line);
  bool quiet() const { return quiet_; }

 private:
  void write(const std::string& line);
  std::mutex mutex_;
  std::ofstream out_;
  bool quiet_;
};

/// Demonstration file of every (task, rate).
using SweepDemos = std::map<std::pair<std::string, double>, std::string>;

/// The shared representation files of the methods that need one ("" where not run).
struct SweepCodecs {
  std::string cat, fast, vq;
  /// The file of `method` ("" for raw).
  const std::string& of(const std::string& method) const;
};

/// Whether the training run that `command` describes still has to run: false (and the command
/// logged as skipped) when the checkpoint at `path` has reached `steps`; else it is logged as
/// run, with --resume and `resume` set when a partial checkpoint is there.
bool still_to_train(const std::string& path, int64_t steps, const std::string& command,
                    SweepLog& log, bool& resume);

/// Trains the tokenizer `options` describes unless options.out already holds options.steps
/// (still_to_train; `command` is logged with " --delta-units X" appended). A finished or partial
/// checkpoint there made in other delta units is an error naming it (a checkpoint that records
/// no units was made in "step").
void train_tokenizer_unless_done(codec::CatTrainOptions options, const std::string& command,
                                 SweepLog& log);

/// The shared tokenizer's training options: train-tokenizer's default recipe (rates drawn from
/// 8–64 Hz, augmentation, schedule) on `files`, with the sweep's preset, steps, batch, lr, seed
/// and config overrides, written to `path`.
codec::CatTrainOptions sweep_tokenizer_options(const FreqSweepOptions& options,
                                               const std::vector<std::string>& files,
                                               const std::string& path);

/// " --set key=value" for every config override (values as train-tokenizer's --set reads them).
std::string set_flags(const nlohmann::json& overrides);

/// Stage 0: what every cell of out/ was made with. The first run writes out/settings.json
/// (demos, seed and every tokenizer and policy budget); a later run into the same out/ must
/// have the same ones, or it would reuse cells made with other settings under its own labels:
/// throws trajcat::Error naming the first setting that differs. Tasks, rates, methods,
/// evaluation episodes, threads and jobs may change (cells are added or re-evaluated). With
/// cat_tokenizer it also records cat_tokenizer_sha256 (core/file_digest.h; directories made
/// before it recorded cat_tokenizer_crc32, which every checkpoint shares, and are not checked).
void check_sweep_settings(const FreqSweepOptions& options);

/// The mechanism of check_sweep_settings, shared with experiment ablate's recon/settings.json:
/// writes `settings` to `path` when there is no file (if `write`), else requires every key to
/// equal the recorded one; a key the file does not record reads as its value in `defaults`
/// (when there), else differs. Throws trajcat::Error "<command>: '<dir>' holds <holds> made
/// with <key> <recorded>, not <value>; ..." for the first that differs, or naming an unreadable
/// file.
void check_recorded_settings(const std::string& path, const nlohmann::json& settings,
                             const nlohmann::json& defaults, const std::string& command,
                             const std::string& dir, const std::string& holds, bool write = true);

/// Stage 1: expert demonstrations of every task at every rate under out/demos, collected
/// unless a readable file with `demos` episodes is there.
SweepDemos collect_sweep_demos(const FreqSweepOptions& options, SweepLog& log);

/// Stage 2: the tokenizer shared by every "cat" cell, out/cat.ckpt, trained on every
/// demonstration file (resumed when partly trained, skipped when finished). Returns its path,
/// or "" when no method needs it.
std::string train_sweep_tokenizer(const FreqSweepOptions& options, const SweepDemos& demos,
                                  SweepLog& log);

/// Stage 2b: the FAST and VQ codecs shared by every "fast" / "vq" cell, out/fast.codec and
/// out/vq.codec, fitted on every demonstration file (kept when a readable one is there).
/// Returns `codecs` with their paths set for the methods that run.
SweepCodecs fit_sweep_codecs(const FreqSweepOptions& options, const SweepDemos& demos,
                             SweepCodecs codecs, SweepLog& log);

/// One cell for every (task, rate, method, training seed), in table order, not yet run.
std::vector<SweepCell> sweep_cells(const FreqSweepOptions& options);

/// "<task>-<fs>hz-<method>-seed<k>": the name of a cell's policy (policies/<stem>.ckpt) and of
/// its evaluation (eval/<stem>.json), fs printed with {:g} (16.7 → "16.7hz").
std::string sweep_cell_stem(const SweepCell& cell);

/// The methods (in options.methods order) with a cell whose report of `episodes` episodes is
/// not under out/eval yet: the ones whose tokenizer, codec and policies still matter. Empty
/// when the sweep is complete (its report can be rebuilt from eval/ alone).
std::vector<std::string> open_methods(const FreqSweepOptions& options);

/// Fills the cell's results (evaluated, counts, rate, Wilson interval, time to success,
/// failures, per-episode success) from its closed-loop report.
void record_cell_report(SweepCell& cell, const ClosedLoopReport& report);

/// Stages 3 and 4 for one cell: its policy trained on the demonstrations of its task and rate
/// (resumed, or skipped when finished), then evaluated in closed loop at its rate. A cell whose
/// report of `episodes` episodes is on disk (out/eval) is done: read back, nothing trained, so
/// a sweep restored from its committed settings.json and eval/ needs no policy (and
/// run_freq_sweep no demonstrations or tokenizer when every cell is done). Fills the cell's
/// results. With `one_thread`
/// the training runs on one libtorch thread and prints nothing (cells run side by side).
void run_sweep_cell(const FreqSweepOptions& options, const SweepDemos& demos,
                    const SweepCodecs& codecs, SweepCell& cell, SweepLog& log,
                    bool one_thread = false);

/// run_sweep_cell on every cell, on `jobs` threads (one libtorch thread each) when jobs > 1;
/// results do not depend on jobs. Throws trajcat::Error naming every cell that failed.
void run_sweep_cells(const FreqSweepOptions& options, const SweepDemos& demos,
                     const SweepCodecs& codecs, std::vector<SweepCell>& cells, SweepLog& log);

/// What a report made from several sweeps says instead of one budget line (eval/sweep_merge.h).
struct SweepReportNotes {
  std::string budget_markdown;  ///< replaces table.md's budget line when not empty
  nlohmann::json sources;       ///< written to sweep.json as "sources" when not null
};

/// Stage 5: under out, each written atomically: table.md (a line stating the budget,
/// sweep_table_markdown of the seed means, the intervals, H1 and H2, failures and time to
/// success), results.csv (one row per policy), summary.csv (one row per task, rate and method),
/// sweep.json (options, cells, summary, hypotheses) and success.png (mean success against rate
/// with its interval, averaged over tasks, then one panel per task). `notes` (sweep-merge):
/// its budget table replaces the budget line, its sources go into sweep.json.
FreqSweepResult write_sweep_report(const FreqSweepOptions& options,
                                   const std::vector<SweepCell>& cells,
                                   const SweepReportNotes& notes = {});

/// The Table-3-shaped markdown: one row per task, two columns (methods) per rate, then
/// the per-task average; a last row of per-rate averages. Success in % (the mean over training
/// seeds), best of a pair bold. A cell not run is "–", and so is every average that would
/// include one (a method run on some tasks or rates only has no average beside the others).
std::string sweep_table_markdown(const std::vector<CellSummary>& cells,
                                 const std::vector<std::string>& tasks,
                                 const std::vector<double>& rates,
                                 const std::vector<std::string>& methods);

}  // namespace trajcat::eval
