#pragma once
/// Statistics of a frequency sweep with several training seeds (eval/freq_sweep.h): the mean
/// success of every (task, rate, method) over its seeds with a bootstrap interval that holds
/// both sources of variance (training seeds and evaluation episodes), and the paper's two
/// hypotheses as paired differences with intervals:
///
///   H1  cat ≥ raw averaged over rates: per task, the mean over rates and seeds of
///       success(cat) − success(raw); overall, its mean over tasks.
///   H2  cat's success varies less across rates than raw's: per task, the standard deviation
///       over rates of the seed-mean success, raw's minus cat's (positive: cat varies less);
///       overall, its mean over tasks.
///
/// Bootstrap (two-stage, `resamples` times): for every (task, rate) the training seeds are drawn
/// with replacement, then the evaluation episodes with replacement; both draws are shared by
/// the methods of that (task, rate), so cat and raw are compared on the same scenes (the sweep
/// evaluates every policy on the same episode seeds) and seed k of cat is paired with seed k of
/// raw. Intervals are the 2.5 % and 97.5 % percentiles. Success values are fractions in [0, 1].

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "trajcat/eval/wilson.h"

namespace trajcat::eval {

struct SweepCell;

/// One (task, rate, method) over its training seeds.
struct CellSummary {
  std::string task;
  double fs = 0;
  std::string method;
  int seeds = 0;                            ///< evaluated training seeds
  int64_t episodes = 0;                     ///< evaluation episodes over every seed
  int64_t successes = 0;                    ///< successes over every seed
  std::vector<double> per_seed;             ///< success of each seed, in seed order
  double mean = 0;                          ///< mean of per_seed
  Interval ci;                              ///< bootstrap 95 % interval of mean
  double mean_time_to_success_s = 0;        ///< over every successful episode (NaN if none)
  std::map<std::string, int64_t> failures;  ///< failure type → episodes, over every seed
};

/// One hypothesis on one task, or on every task ("all").
struct HypothesisTest {
  std::string hypothesis;  ///< "H1" or "H2"
  std::string task;        ///< a task name or "all"
  double estimate = 0;     ///< the statistic of the header (a difference of fractions)
  Interval ci;             ///< bootstrap 95 % interval
  std::string verdict;     ///< one sentence: which way the interval points
};

struct SweepStatistics {
  std::vector<CellSummary> cells;     ///< in the order (task, rate, method) of the arguments
  std::vector<HypothesisTest> tests;  ///< H1 then H2, per task then "all"; empty without cat+raw
  int resamples = 0;
};

/// Summarizes the evaluated cells (cells not evaluated are left out; a (task, rate, method)
/// with no evaluated seed is absent from `cells`). H1 needs both "cat" and "raw" at a rate of
/// a task, H2 also two or more such rates; tests that cannot be formed are omitted.
/// Deterministic for a `seed`. Throws trajcat::Error when resamples < 100 or a cell's episode
/// successes disagree with its counts.
SweepStatistics summarize_sweep(const std::vector<SweepCell>& cells,
                                const std::vector<std::string>& tasks,
                                const std::vector<double>& rates,
                                const std::vector<std::string>& methods, int resamples = 2000,
                                uint64_t seed = 0);

}  // namespace trajcat::eval
