// trajcat_cat_speed: one configuration of the CAT tokenizer timed the way
// ../shared/bench/ref_cat.py times its own (bench/compare_reference.sh runs both side by side):
//   build/bench/trajcat_cat_speed --preset small --N 16 [--batch 64] [--threads 2] [--steps 20]
// prints one JSON object: training step time and samples/s (forward, loss, backward, gradient
// clipping and AdamW, as train-tokenizer does), batch-1 encode and decode latency, the model's
// analytic FLOPs per step and the GFLOP/s they give. --gemm adds the machine's fp32 GEMM peak
// measured in the same process on square matrices, best of several sizes, of at::mm
// (libtorch's BLAS) and of nn::linear (trajcat's products, oneDNN);
// --profile train|decode prints libtorch's per-op profile (self time, top ops) to stderr.

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <c10/core/InferenceMode.h>
#include <torch/csrc/autograd/grad_mode.h>
#include <torch/csrc/autograd/profiler_legacy.h>
#include <torch/types.h>
#include <nlohmann/json.hpp>

#include <torch/optim/adamw.h>

#include "trajcat/codec/cat_loss.h"
#include "trajcat/codec/cat_model.h"
#include "trajcat/core/malloc_tuning.h"
#include "trajcat/nn/adamw_step.h"
#include "trajcat/nn/linear.h"
#include "trajcat/nn/trainer_scaffold.h"

namespace {

using trajcat::codec::CatConfig;
using trajcat::codec::CatModel;
using Clock = std::chrono::steady_clock;

struct Args {
  std::string preset = "small";
  int64_t n = 16;
  int64_t batch = 64;
  int64_t action_dim = 7;
  int threads = 2;
  int64_t steps = 20;
  int64_t warmup = 3;
  int64_t latency_iters = 50;
  bool gemm = false;
  std::string profile;  // "", "train" or "decode"
};

Args parse(int argc, char** argv) {
  Args a;
  for (int i = 1; i < argc; ++i) {
    const std::string key = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "trajcat_cat_speed: %s needs a value\n", key.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (key == "--preset")
      a.preset = value();
    else if (key == "--N")
      a.n = std::stoll(value());
    else if (key == "--batch")
      a.batch = std::stoll(value());
    else if (key == "--A")
      a.action_dim = std::stoll(value());
    else if (key == "--threads")
      a.threads = std::stoi(value());
    else if (key == "--steps")
      a.steps = std::stoll(value());
    else if (key == "--warmup")
      a.warmup = std::stoll(value());
    else if (key == "--latency-iters")
      a.latency_iters = std::stoll(value());
    else if (key == "--gemm")
      a.gemm = true;
    else if (key == "--profile")
      a.profile = value();
    else {
      std::fprintf(stderr, "trajcat_cat_speed: unknown argument %s\n", key.c_str());
      std::exit(2);
    }
  }
  return a;
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

/// Multiply-adds ×2 of a stack of `layers` blocks over T tokens whose last block computes only
/// R output rows (nn::Transformer::forward_rows: keys and values of all T, the rest of R).
double stack_flops(const CatConfig& c, int64_t layers, double T, double R) {
  const double d = static_cast<double>(c.d_model), f = static_cast<double>(c.ffn_mult);
  const double full = 2.0 * T * (4.0 * d * d + 2.0 * f * d * d)  // qkv, out, FFN
                      + 4.0 * T * T * d;                         // q·kᵀ and softmax·v
  const double last =
      2.0 * (T * 2.0 * d * d + R * (2.0 * d * d + 2.0 * f * d * d)) + 4.0 * R * T * d;
  return static_cast<double>(layers - 1) * full + last;
}

/// Multiply-adds ×2 of every matrix product of the encoder and of the decoder for B chunks of N
/// steps.
struct ForwardFlops {
  double encoder = 0, decoder = 0;
  double total() const { return encoder + decoder; }
};

ForwardFlops forward_flops(const CatConfig& c, int64_t B, int64_t N) {
  const double d = static_cast<double>(c.d_model), K = static_cast<double>(c.num_latents);
  const double n = static_cast<double>(N), T = K + n;
  const double D = static_cast<double>(c.action_dim);
  const double Dz = static_cast<double>(c.resolved_latent_dim());
  const double sinusoidal = 2.0 * (64.0 * d + d * d);  // one SinusoidalEmbedding call
  const double freq = c.freq_conditioning ? sinusoidal : 0.0;
  ForwardFlops f;
  f.encoder = stack_flops(c, c.encoder_layers, T, K) + 2.0 * n * D * d + 2.0 * K * d * Dz + freq;
  f.decoder = stack_flops(c, c.decoder_layers, T, n) + 2.0 * K * Dz * d + 2.0 * n * d * D + freq +
              (c.query_time_embedding ? n * sinusoidal : 0.0);
  f.encoder *= static_cast<double>(B);
  f.decoder *= static_cast<double>(B);
  return f;
}

/// Best fp32 GEMM rate (GFLOP/s) on square matrices with the current threads, of at::mm
/// (libtorch's BLAS, what the reference's products run on) or of nn::linear (trajcat's
/// products: oneDNN where built in, src/nn/onednn_gemm.h).
double gemm_peak_gflops(bool trajcat_linear) {
  at::NoGradGuard no_grad;
  double best = 0.0;
  for (int64_t n : {256, 512, 768, 1024}) {
    at::Tensor a = at::randn({n, n}), b = at::randn({n, n}), c = at::empty({n, n});
    const auto product = [&] {
      if (trajcat_linear) {
        c = trajcat::nn::linear(a, b, at::Tensor());
      } else {
        at::mm_out(c, a, b);
      }
    };
    product();
    const int reps = n <= 512 ? 20 : 5;
    for (int round = 0; round < 3; ++round) {
      Clock::time_point t0 = Clock::now();
      for (int r = 0; r < reps; ++r) product();
      best = std::max(best, 2.0 * n * n * n * reps / seconds_since(t0) / 1e9);
    }
  }
  return best;
}

/// Per-op self and total CPU time of the profiled events, top 25 by self time, to stderr.
void print_profile(const torch::autograd::profiler::thread_event_lists& lists, int64_t reps) {
  struct Row {
    int64_t calls = 0;
    double self_us = 0, total_us = 0;
  };
  std::map<std::string, Row> rows;
  double all_self = 0;
  for (const auto& list : lists) {
    struct Open {
      const torch::autograd::profiler::LegacyEvent* push;
      double child_us;
    };
    std::vector<Open> stack;
    for (const auto& e : list) {
      if (e.kindStr() == "push") {
        stack.push_back({&e, 0.0});
      } else if (e.kindStr() == "pop" && !stack.empty()) {
        Open open = stack.back();
        stack.pop_back();
        const double total = open.push->cpuElapsedUs(e);
        Row& row = rows[open.push->name()];
        row.calls += 1;
        row.total_us += total;
        row.self_us += total - open.child_us;
        all_self += total - open.child_us;
        if (!stack.empty()) stack.back().child_us += total;
      }
    }
  }
  std::vector<std::pair<std::string, Row>> sorted(rows.begin(), rows.end());
  std::sort(sorted.begin(), sorted.end(),
            [](const auto& a, const auto& b) { return a.second.self_us > b.second.self_us; });
  std::fprintf(stderr, "%-44s %8s %12s %12s %6s\n", "op (per iteration)", "calls", "self ms",
               "total ms", "self%");
  for (size_t i = 0; i < std::min<size_t>(25, sorted.size()); ++i) {
    const Row& r = sorted[i].second;
    std::fprintf(stderr, "%-44s %8.1f %12.3f %12.3f %5.1f%%\n", sorted[i].first.c_str(),
                 static_cast<double>(r.calls) / reps, r.self_us / 1e3 / reps,
                 r.total_us / 1e3 / reps, 100.0 * r.self_us / all_self);
  }
  int64_t all_calls = 0;
  for (const auto& [name, row] : sorted) all_calls += row.calls;
  std::fprintf(stderr, "%-44s %8.1f %12.3f\n", "all ops", static_cast<double>(all_calls) / reps,
               all_self / 1e3 / reps);
}

struct Trainer {
  CatModel model;
  torch::optim::AdamW optimizer;
  at::Tensor actions, fs;

  Trainer(const CatConfig& config, int64_t batch, int64_t n)
      : model(config),
        optimizer(model->parameters(), torch::optim::AdamWOptions(1e-4)),
        actions(at::randn({batch, n, config.action_dim})),
        fs(at::full({batch}, 20.0)) {}

  double step() {
    auto out = model->forward(actions, fs);
    auto loss = trajcat::codec::cat_loss(model->config(), out.reconstruction, out.latents, actions);
    trajcat::nn::clear_gradients(optimizer);
    loss.total.backward();
    trajcat::nn::clip_and_step(optimizer, 1.0);
    return loss.total.item<double>();
  }
};

template <typename F>
void profile_region(const char* what, int64_t reps, F&& body) {
  namespace prof = torch::autograd::profiler;
  prof::enableProfilerLegacy(
      torch::profiler::impl::ProfilerConfig(torch::profiler::impl::ProfilerState::CPU));
  for (int64_t i = 0; i < reps; ++i) body();
  std::fprintf(stderr, "profile: %s, %lld iterations\n", what, static_cast<long long>(reps));
  print_profile(prof::disableProfilerLegacy(), reps);
}

}  // namespace

int main(int argc, char** argv) {
  trajcat::tune_malloc_for_large_buffers();  // as the trajcat programs do
  const Args a = parse(argc, argv);
  at::set_num_threads(a.threads);
  if (getenv("TC_FTZ")) at::globalContext().setFlushDenormal(true);
  torch::manual_seed(0);
  CatConfig config = CatConfig::preset(a.preset);
  config.action_dim = a.action_dim;

  nlohmann::json result = {{"impl", "trajcat"},
                           {"preset", a.preset},
                           {"N", a.n},
                           {"batch", a.batch},
                           {"threads", a.threads}};
  if (a.gemm) {
    result["gemm_peak_gflops"] = gemm_peak_gflops(false);
    result["linear_peak_gflops"] = gemm_peak_gflops(true);
  }

  Trainer trainer(config, a.batch, a.n);
  int64_t params = 0;
  for (const auto& p : trainer.model->parameters()) params += p.numel();
  result["params"] = params;
  for (int64_t i = 0; i < a.warmup; ++i) trainer.step();
  if (a.profile == "train") profile_region("training step", 3, [&] { trainer.step(); });
  double loss = 0;
  Clock::time_point t0 = Clock::now();
  for (int64_t i = 0; i < a.steps; ++i) loss = trainer.step();
  const double step_s = seconds_since(t0) / static_cast<double>(a.steps);
  const double flops = 3.0 * forward_flops(config, a.batch, a.n).total();  // backward ≈ 2× forward
  result["step_s"] = step_s;
  result["samples_per_s"] = static_cast<double>(a.batch) / step_s;
  result["train_gflop_per_step"] = flops / 1e9;
  result["train_gflops"] = flops / step_s / 1e9;
  result["loss"] = loss;

  // Batch-1 latency, as the tokenizer's array entry points run it.
  CatModel& model = trainer.model;
  model->eval();
  c10::InferenceMode inference;
  at::Tensor one = trainer.actions.narrow(0, 0, 1), fs1 = trainer.fs.narrow(0, 0, 1);
  at::Tensor z = model->encode(one, fs1);
  for (int i = 0; i < 5; ++i) model->decode(z, fs1, a.n);
  if (a.profile == "decode")
    profile_region("batch-1 decode", 20, [&] { model->decode(z, fs1, a.n); });
  t0 = Clock::now();
  for (int64_t i = 0; i < a.latency_iters; ++i) model->encode(one, fs1);
  result["encode_b1_ms"] = seconds_since(t0) / static_cast<double>(a.latency_iters) * 1e3;
  t0 = Clock::now();
  for (int64_t i = 0; i < a.latency_iters; ++i) model->decode(z, fs1, a.n);
  const double decode_s = seconds_since(t0) / static_cast<double>(a.latency_iters);
  result["decode_b1_ms"] = decode_s * 1e3;
  result["decode_b1_gflops"] = forward_flops(config, 1, a.n).decoder / decode_s / 1e9;
  std::printf("%s\n", result.dump().c_str());
  return 0;
}
