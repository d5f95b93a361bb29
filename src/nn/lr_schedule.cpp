#include "trajcat/nn/lr_schedule.h"

#include <algorithm>
#include <cmath>

#include "trajcat/core/error.h"

namespace trajcat::nn {

double warmup_cosine_lr(int64_t step, int64_t steps, int64_t warmup, double lr, double lr_min) {
  TRAJCAT_CHECK(steps >= 1 && step >= 0 && warmup >= 0,
                "learning-rate schedule: step {} of {} with {} warmup steps (expected steps >= 1, "
                "step >= 0, warmup >= 0)",
                step, steps, warmup);
  TRAJCAT_CHECK(std::isfinite(lr) && lr > 0 && std::isfinite(lr_min) && lr_min >= 0 && lr_min <= lr,
                "learning-rate schedule: lr {} → lr_min {} (expected 0 <= lr_min <= lr, lr > 0)",
                lr, lr_min);
  if (warmup > 0 && step < warmup) {
    return lr * static_cast<double>(step + 1) / static_cast<double>(warmup);
  }
  const double span = static_cast<double>(std::max<int64_t>(1, steps - warmup));
  const double progress = std::min(1.0, static_cast<double>(step - warmup) / span);
  return lr_min + 0.5 * (lr - lr_min) * (1.0 + std::cos(M_PI * progress));
}

}  // namespace trajcat::nn
