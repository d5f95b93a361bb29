#pragma once
/// The paper's tokenizer ablations by one command (`trajcat experiment ablate`): for every
/// variant of a study, a CAT tokenizer trained with that one change over train-tokenizer's
/// recipe, measured two ways —
///   reconstruction: trained on the training episodes of real data (e.g. G1, episodes 0–89),
///     NMSE against the recorded actions on its held-out episodes (90–99) at every rate of
///     `recon_rates` (inside the trained 8–64 Hz range and beyond it);
///   closed loop: a freq-sweep (eval/freq_sweep.h) with method cat only, the variant's
///     tokenizer trained on the simulated demonstrations of every task and rate, policies per
///     task, rate and training seed, mean success with its bootstrap interval.
/// Studies and variants (the reference, F-RoPE / K = 4 / λ = 0.1 / causal, is in every study
/// and trained once):
///   pos     pos_encoding frope | learned | none
///   k       num_latents 1 | 2 | 4 | 8
///   lambda  lambda 0 | 0.01 | 0.1 | 1
///   mask    decoder_mask causal | full
///
/// Layout of `out`:
///   recon/<variant>/cat.ckpt, recon/<variant>/recon.json   reconstruction tokenizer + figures
///   recon/settings.json     what the reconstructions were made with (data, episodes, budget,
///                           units, seed): a rerun with others is refused; a recon.json of every
///                           rate is reused without its tokenizer
///   sweeps/<variant>/...                                   one freq-sweep per variant
///   demos/                                                 demonstrations shared by the sweeps
///   table.md, results.csv, ablation.json, ablation.png, commands.log
/// It resumes like freq-sweep: finished stages are skipped, partial checkpoints resumed.
/// With `report_only` nothing is trained, collected or evaluated: the report is made from the
/// finished stages alone, and a variant with an unfinished stage shows "not finished" there.
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trajcat/eval/sweep_statistics.h"

namespace trajcat::eval {

struct AblationVariant {
  std::string study;         ///< "pos", "k", "lambda", "mask"
  std::string name;          ///< directory name, e.g. "k2" ("reference" for the shared one)
  std::string label;         ///< table label, e.g. "K = 2"
  nlohmann::json overrides;  ///< CatConfig fields over the recipe
  bool reference = false;    ///< the shared reference variant
};

/// The variants of `studies` in table order, the reference once (first). Throws trajcat::Error
/// for an unknown study.
std::vector<AblationVariant> ablation_variants(const std::vector<std::string>& studies);

struct AblationOptions {
  std::vector<std::string> studies = {"pos", "k", "lambda", "mask"};
  std::string out;
  uint64_t seed = 0;
  // Reconstruction on real data ("" = skipped).
  std::vector<std::string> recon_data;
  std::string recon_train_episodes = "0-89";
  std::string recon_test_episodes = "90-99";
  double recon_input_fs = 0;  ///< rate for files that record none (0 = none)
  std::vector<double> recon_rates = {10, 30, 60, 75};
  // Closed loop (no tasks = skipped).
  std::vector<std::string> tasks = {"lift", "stack"};
  std::vector<double> rates = {10, 50};
  int demos = 100;
  int episodes = 100;
  int train_seeds = 3;
  // Budgets: every tokenizer, every policy.
  std::string cat_preset = "small";
  int64_t cat_steps = 10000;
  int64_t cat_batch = 64;
  std::string cat_delta_units = "second";  ///< CatTrainOptions::delta_units of every tokenizer
  std::string policy_preset = "small";
  int64_t policy_steps = 3000;
  int64_t policy_batch = 64;
  int threads = 0;
  int jobs = 1;  ///< policies at once inside each sweep (freq-sweep's --jobs)
  /// Where every tokenizer and policy trains and the policies run (FreqSweepOptions::device);
  /// the held-out reconstruction is measured on the CPU.
  std::string device = "cpu";
  bool quiet = false;
  /// Train, collect and evaluate nothing: report the finished stages only (--report-only).
  bool report_only = false;
  /// Throws trajcat::Error naming the option on impossible values.
  void validate() const;
  nlohmann::json to_json() const;
};

/// One variant's figures.
struct AblationRow {
  AblationVariant variant;
  std::vector<std::pair<double, double>> recon;  ///< (rate, NMSE against the recorded actions)
  std::vector<CellSummary> success;              ///< per task and rate (method cat)
  /// False when report_only found a stage of this variant unfinished: the figures of that
  /// stage are empty (every recon rate, or every closed-loop cell, is reported or none is).
  bool finished = true;
};

struct AblationResult {
  std::vector<AblationRow> rows;
  std::string table_path, csv_path, plot_path;
};

/// The whole experiment: every variant's reconstruction and closed-loop stages, then the
/// report. Throws trajcat::Error on bad options or a failed stage.
AblationResult run_ablation(const AblationOptions& options);

/// The report: one table per study in the paper's layout (variant rows; reconstruction NMSE
/// per rate, then success per task and rate with its interval), a CSV, a JSON and a plot.
AblationResult write_ablation_report(const AblationOptions& options,
                                     const std::vector<AblationRow>& rows);

}  // namespace trajcat::eval
