#pragma once
/// Several frequency sweeps (eval/freq_sweep.h) reported as one (`trajcat experiment
/// sweep-merge`): the protocol's sweep is run in pieces that fit a machine's budget (one task
/// per piece, each with its own demonstrations, tokenizer and policy budget), and H1 / H2 over
/// every task need all their cells in one bootstrap. Each source directory must hold the
/// sweep.json its freq-sweep wrote and the evaluation report eval/<stem>.json of every cell it
/// lists (eval/freq_sweep.h, sweep_cell_stem); nothing is trained or evaluated again.
///
/// The merged report is write_sweep_report's (table.md, results.csv, summary.csv, sweep.json,
/// success.png under `out`, commands.log appended) with a table of the sources in place of the
/// budget line and "sources" (each directory and its options) in sweep.json. Tasks keep the
/// order of the sources, rates are sorted, methods keep the order they first appear in.

#include <cstdint>
#include <string>
#include <vector>

#include "trajcat/eval/freq_sweep.h"

namespace trajcat::eval {

struct SweepMergeOptions {
  std::vector<std::string> sweeps;  ///< freq-sweep output directories, ≥ 1
  std::string out;                  ///< where the merged report goes (created)
  int bootstrap = 2000;             ///< resamples of the intervals, ≥ 100
  uint64_t seed = 0;                ///< bootstrap seed
  bool quiet = false;

  /// Throws trajcat::Error naming the option on impossible values.
  void validate() const;
};

/// Reads every source and writes the merged report. Throws trajcat::Error naming the file on a
/// missing or unreadable sweep.json or evaluation report, a report that is not the cell it is
/// listed as (task, rate, episodes), and a task that two sources both hold (its cells would be
/// paired across different demonstrations and tokenizers).
FreqSweepResult merge_sweeps(const SweepMergeOptions& options);

}  // namespace trajcat::eval
