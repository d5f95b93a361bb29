#pragma once
/// Thread count for small inference calls. At batch 1 every matrix product of the CAT tokenizer
/// or a policy is a few MFLOP: waking a second OpenMP thread for it costs more than the product
/// (a futex wake per parallel region with passive waiting, and much more when other processes
/// hold the cores), so batch-1 encode/decode/act ran 2-3× slower on 2 threads than on 1 on this
/// project's shared machine (docs/performance.md). A guard limits the calling thread (only: the
/// OpenMP thread count is per thread) to one thread for work below a size and restores it.
/// No libtorch here.

#include <cstdint>

namespace trajcat::nn {

/// Floating-point operations per matrix product below which one thread is used: the small
/// preset's batch-1 products (2.6–7 MFLOP) stay on one thread, the paper preset's (up to 42
/// MFLOP, split over the threads by nn::linear) get them all.
inline constexpr double kSingleThreadFlops = 16e6;

/// While alive, OpenMP parallel regions started by this thread (libtorch's kernels, OpenBLAS)
/// use one thread when `largest_product_flops` < kSingleThreadFlops; otherwise nothing changes.
/// The environment variable TRAJCAT_NO_INFERENCE_THREAD_LIMIT (any value) turns the limit off
/// (for measuring what it buys).
class InferenceThreads {
 public:
  explicit InferenceThreads(double largest_product_flops);
  ~InferenceThreads();
  InferenceThreads(const InferenceThreads&) = delete;
  InferenceThreads& operator=(const InferenceThreads&) = delete;

 private:
  int previous_ = 0;  // 0 = unchanged
};

/// 2·rows·in·out: the FLOPs of a [rows, in] × [in, out] product.
inline double product_flops(int64_t rows, int64_t in, int64_t out) {
  return 2.0 * static_cast<double>(rows) * static_cast<double>(in) * static_cast<double>(out);
}

}  // namespace trajcat::nn
