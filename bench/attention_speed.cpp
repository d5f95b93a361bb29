// trajcat_attention_speed: attention alone, the fused CPU kernel (src/nn/fused_attention.h)
// against libtorch's bmm–softmax–bmm, in one process:
//   build/bench/trajcat_attention_speed [--threads 2]
// prints, for [256, L, 32] (B = 64 chunks × 4 heads, the small preset) and L = 20 and 54, the
// best of 5 × 30 calls of forward + backward and of forward alone, in milliseconds.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/grad_mode.h>

#include "nn/fused_attention.h"
#include "trajcat/core/malloc_tuning.h"

namespace {

template <class F>
double best_ms(F&& f) {
  for (int i = 0; i < 3; ++i) f();
  double best = 1e30;
  for (int round = 0; round < 5; ++round) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < 30; ++i) f();
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::min(best, s / 30 * 1e3);
  }
  return best;
}

}  // namespace

int main(int argc, char** argv) {
  trajcat::tune_malloc_for_large_buffers();  // as the trajcat programs do
  int threads = 2;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--threads") == 0) threads = std::stoi(argv[i + 1]);
  }
  at::set_num_threads(threads);
  at::manual_seed(0);
  for (int64_t L : {20, 54}) {
    at::Tensor q = at::randn({256, L, 32}).requires_grad_();
    at::Tensor k = at::randn({256, L, 32}).requires_grad_();
    at::Tensor v = at::randn({256, L, 32}).requires_grad_();
    at::Tensor bias = at::zeros({1, L, L});
    const double scale = 1.0 / std::sqrt(32.0);
    auto unfused = [&] {
      at::Tensor s = at::bmm(q, k.transpose(1, 2)).mul_(scale);
      s.add_(bias);
      return at::bmm(at::softmax(s, -1), v);
    };
    auto fused = [&] { return trajcat::nn::fused_attention(q, k, v, bias, scale); };
    const double unfused_train = best_ms([&] { unfused().sum().backward(); });
    const double fused_train = best_ms([&] { fused().sum().backward(); });
    at::NoGradGuard no_grad;
    const double unfused_fwd = best_ms(unfused), fused_fwd = best_ms(fused);
    std::printf(
        "threads %d L %lld: forward+backward bmm %.3f ms, fused %.3f ms; forward bmm %.3f ms, "
        "fused %.3f ms\n",
        threads, static_cast<long long>(L), unfused_train, fused_train, unfused_fwd, fused_fwd);
  }
  return 0;
}
