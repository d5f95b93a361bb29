#include "trajcat/nn/inference_threads.h"

#include <cstdlib>

#include <omp.h>

namespace trajcat::nn {

namespace {

bool limit_enabled() {
  static const bool enabled = std::getenv("TRAJCAT_NO_INFERENCE_THREAD_LIMIT") == nullptr;
  return enabled;
}

}  // namespace

InferenceThreads::InferenceThreads(double largest_product_flops) {
  if (!limit_enabled()) return;
  const int current = omp_get_max_threads();
  if (current > 1 && largest_product_flops < kSingleThreadFlops) {
    previous_ = current;
    omp_set_num_threads(1);
  }
}

InferenceThreads::~InferenceThreads() {
  if (previous_ > 0) omp_set_num_threads(previous_);
}

}  // namespace trajcat::nn
