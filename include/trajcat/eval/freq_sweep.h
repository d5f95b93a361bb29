#pragma once
/// The frequency experiment (`trajcat experiment freq-sweep`), the paper's RoboTwin protocol on
/// trajcat's suite (hypotheses H1/H2): for every task and control rate, collect expert
/// demonstrations; train ONE CAT tokenizer on the union of every task and rate; for every task
/// and rate train one policy per method ("cat": CAT latents, "raw": normalized action chunks)
/// with the same backbone, steps, batch and seed; evaluate each at its rate in closed loop; and
/// write a table shaped like the paper's Table 3 (task × rate × method, averages per rate and
/// per task), a CSV, a PNG plot of success against rate, and a log of every stage as the
/// equivalent trajcat command.
///
/// Layout of `out`:
///   demos/<task>-<fs>hz.hdf5          expert demonstrations (seeds seed, seed+1, ...)
///   cat.ckpt                          the shared tokenizer (+ cat.metrics.jsonl)
///   policies/<task>-<fs>hz-<method>.ckpt (+ .metrics.jsonl)
///   eval/<task>-<fs>hz-<method>.json  closed-loop reports (seeds 10000 + seed, ...)
///   table.md, results.csv, success.png, sweep.json, commands.log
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

namespace trajcat::eval {

struct FreqSweepOptions {
  std::vector<std::string> tasks = {"lift", "stack", "peg-insert"};
  std::vector<double> rates = {10, 16.7, 25, 50};
  std::vector<std::string> methods = {"cat", "raw"};
  int demos = 50;     ///< demonstrations per task and rate
  int episodes = 50;  ///< evaluation episodes per cell
  std::string out;
  uint64_t seed = 0;
  // The shared tokenizer.
  std::string cat_preset = "small";
  int64_t cat_steps = 3000;
  int64_t cat_batch = 32;
  double cat_lr = 1e-3;
  double cat_augment_shift = 0.5;
  std::string cat_latent_norm = "none";
  // Every policy (identical for every method).
  std::string policy_preset = "small";
  int64_t policy_steps = 2000;
  int64_t policy_batch = 64;
  double policy_lr = 3e-4;
  int threads = 0;  ///< 0 = all cores (per job when jobs > 1: 1)
  /// Cells (policy training + evaluation) run on this many threads at once, each with one
  /// libtorch thread; results do not depend on it.
  int jobs = 1;
  bool quiet = false;
  /// Throws trajcat::Error naming the option on impossible values.
  void validate() const;
  nlohmann::json to_json() const;
};

struct SweepCell {
  std::string task;
  double fs = 0;
  std::string method;
  bool evaluated = false;
  int64_t successes = 0;
  int64_t episodes = 0;
  double success_rate = 0;
  double ci_low = 0, ci_high = 0;
  double mean_time_to_success_s = 0;  ///< NaN when no success
  double train_wall_s = 0;  ///< policy training time (0 when resumed from a finished file)
};

struct FreqSweepResult {
  std::vector<SweepCell> cells;
  std::string table_path, csv_path, plot_path, log_path;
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

/// Stage 0: what every cell of out/ was made with. The first run writes out/settings.json
/// (demos, seed and every tokenizer and policy budget); a later run into the same out/ must
/// have the same ones, or it would reuse cells made with other settings under its own labels:
/// throws trajcat::Error naming the first setting that differs. Tasks, rates, methods,
/// evaluation episodes, threads and jobs may change (cells are added or re-evaluated).
void check_sweep_settings(const FreqSweepOptions& options);

/// Stage 1: expert demonstrations of every task at every rate under out/demos, collected
/// unless a readable file with `demos` episodes is there.
SweepDemos collect_sweep_demos(const FreqSweepOptions& options, SweepLog& log);

/// Stage 2: the tokenizer shared by every "cat" cell, out/cat.ckpt, trained on every
/// demonstration file (resumed when partly trained, skipped when finished). Returns its path,
/// or "" when no method needs it.
std::string train_sweep_tokenizer(const FreqSweepOptions& options, const SweepDemos& demos,
                                  SweepLog& log);

/// One (task, rate, method) cell for every combination, in table order, not yet run.
std::vector<SweepCell> sweep_cells(const FreqSweepOptions& options);

/// Stages 3 and 4 for one cell: its policy trained on the demonstrations of its task and rate
/// (resumed, or skipped when finished), then evaluated in closed loop at its rate (a report
/// with `episodes` episodes on disk is reused). Fills the cell's results. With `one_thread`
/// the training runs on one libtorch thread and prints nothing (cells run side by side).
void run_sweep_cell(const FreqSweepOptions& options, const SweepDemos& demos,
                    const std::string& tokenizer, SweepCell& cell, SweepLog& log,
                    bool one_thread = false);

/// run_sweep_cell on every cell, on `jobs` threads (one libtorch thread each) when jobs > 1;
/// results do not depend on jobs. Throws trajcat::Error naming every cell that failed.
void run_sweep_cells(const FreqSweepOptions& options, const SweepDemos& demos,
                     const std::string& tokenizer, std::vector<SweepCell>& cells, SweepLog& log);

/// Stage 5: table.md (sweep_table_markdown under a line stating the budget), results.csv,
/// sweep.json (options and cells) and success.png (success against rate, averaged over tasks,
/// then one panel per task) under out, each written atomically.
FreqSweepResult write_sweep_report(const FreqSweepOptions& options,
                                   const std::vector<SweepCell>& cells);

/// The Table-3-shaped markdown: one row per task, two columns (methods) per rate, then
/// the per-task average; a last row of per-rate averages. Success in %, best of a pair bold.
std::string sweep_table_markdown(const std::vector<SweepCell>& cells,
                                 const std::vector<std::string>& tasks,
                                 const std::vector<double>& rates,
                                 const std::vector<std::string>& methods);

}  // namespace trajcat::eval
