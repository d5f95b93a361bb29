#pragma once
/// Checks train-tokenizer and train-policy run before any work: their outputs (the checkpoint
/// at --out and the metrics JSONL beside it) against their inputs, and whether one training
/// step fits in memory.

#include <string>
#include <vector>

#include "trajcat/codec/cat_trainer.h"

namespace trajcat::cli {

/// "<dir>/<stem>.metrics.jsonl" next to the checkpoint (what the trainers write).
std::string metrics_path_beside(const std::string& checkpoint);

/// check_output on --out (a checkpoint) and its metrics file against `inputs`. With --resume
/// the checkpoint is read and rewritten in place (explicit), so it must exist.
void check_training_outputs(const std::string& out, const std::vector<std::string>& inputs,
                            bool resume, bool overwrite);

/// Rough bytes one CAT training step holds (activations kept for backward, dominated by the
/// attention maps): layers · batch · (3 · heads · L² + 16 · L · d) · 4 with L = N + K.
double estimate_cat_step_bytes(int64_t layers, int64_t heads, int64_t d_model, int64_t k,
                               int64_t batch, int64_t n);

/// Refuses (trajcat::Error naming the window, N and the estimate) a window or chunk whose
/// training step would need more than half of this machine's memory. The rates come from
/// --fs-mix or, without it, from the data (read once, actions only).
void check_cat_memory(const codec::CatTrainOptions& o);

}  // namespace trajcat::cli
