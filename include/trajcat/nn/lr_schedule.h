#pragma once
/// The learning-rate schedule of trajcat's trainers (tokenizer, policies).
#include <cstdint>

namespace trajcat::nn {

/// lr at `step` (0-based): linear warmup from lr/warmup to lr over `warmup` steps, then cosine
/// decay from lr to lr_min at `steps` (held at lr_min after it). A run with warmup ≥ steps ends
/// inside its warmup, below lr: the tokenizer trainer passes min(--warmup, steps / 5) so that
/// a short run still reaches its peak; the policy trainer passes --warmup as given (its tests
/// use a 100-step warmup over 20 steps to keep AdamW's rounding small, docs/distributed.md).
/// Throws trajcat::Error unless steps ≥ 1, step ≥ 0, warmup ≥ 0, lr > 0 finite and
/// 0 ≤ lr_min ≤ lr.
double warmup_cosine_lr(int64_t step, int64_t steps, int64_t warmup, double lr, double lr_min);

}  // namespace trajcat::nn
