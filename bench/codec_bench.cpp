// CAT tokenizer speed on this machine's CPU:
//   build/bench/trajcat_codec_bench      (bench/run_codec_bench.sh prints the table)
// Training throughput (samples/s: forward + backward + AdamW step on a batch of chunks) and
// batch-1 latency of encode and decode, for the small and paper presets at N = 16 and 50,
// action dim 7, K = 4, on all cores (at::set_num_threads(hardware_concurrency)). Wall-clock
// time (UseRealTime): OpenMP worker threads make per-thread CPU time meaningless here.

#include <benchmark/benchmark.h>

#include <thread>

#include <ATen/ATen.h>
#include <ATen/Parallel.h>
#include <torch/csrc/autograd/grad_mode.h>
#include <torch/types.h>

#include <torch/optim/adamw.h>

#include "trajcat/codec/cat_loss.h"
#include "trajcat/codec/cat_model.h"
#include "trajcat/core/malloc_tuning.h"
#include "trajcat/nn/adamw_step.h"
#include "trajcat/nn/trainer_scaffold.h"

namespace {

using trajcat::codec::CatConfig;
using trajcat::codec::CatModel;

constexpr int64_t kActionDim = 7;
const char* kPresets[] = {"small", "paper"};

CatModel make_model(int64_t preset) {
  at::set_num_threads(static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  torch::manual_seed(0);
  CatConfig config = CatConfig::preset(kPresets[preset]);
  config.action_dim = kActionDim;
  return CatModel(config);
}

void BM_TrainStep(benchmark::State& state) {
  CatModel model = make_model(state.range(0));
  const int64_t n = state.range(1), batch = state.range(2);
  torch::optim::AdamW optimizer(model->parameters(), torch::optim::AdamWOptions(1e-4));
  at::Tensor actions = at::randn({batch, n, kActionDim}) * 0.3;
  at::Tensor fs = at::full({batch}, static_cast<double>(n));
  for (auto _ : state) {
    auto out = model->forward(actions, fs);
    auto loss = trajcat::codec::cat_loss(model->config(), out.reconstruction, out.latents, actions);
    trajcat::nn::clear_gradients(optimizer);
    loss.total.backward();
    trajcat::nn::clip_and_step(optimizer, 1.0);
  }
  state.counters["samples/s"] =
      benchmark::Counter(static_cast<double>(batch), benchmark::Counter::kIsIterationInvariantRate);
}

void BM_Encode(benchmark::State& state) {
  CatModel model = make_model(state.range(0));
  model->eval();
  torch::NoGradGuard no_grad;
  const int64_t n = state.range(1);
  at::Tensor actions = at::randn({1, n, kActionDim}) * 0.3;
  at::Tensor fs = at::full({1}, static_cast<double>(n));
  for (auto _ : state) benchmark::DoNotOptimize(model->encode(actions, fs));
}

void BM_Decode(benchmark::State& state) {
  CatModel model = make_model(state.range(0));
  model->eval();
  torch::NoGradGuard no_grad;
  const int64_t n = state.range(1);
  at::Tensor fs = at::full({1}, static_cast<double>(n));
  at::Tensor z = model->encode(at::randn({1, n, kActionDim}) * 0.3, fs);
  for (auto _ : state) benchmark::DoNotOptimize(model->decode(z, fs, n));
}

// Args: preset (0 small, 1 paper), N, batch.
BENCHMARK(BM_TrainStep)
    ->Args({0, 16, 64})
    ->Args({0, 50, 64})
    ->Args({1, 16, 64})
    ->Args({1, 50, 64})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(3.0)
    ->UseRealTime();
BENCHMARK(BM_Encode)
    ->Args({0, 16})
    ->Args({0, 50})
    ->Args({1, 16})
    ->Args({1, 50})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();
BENCHMARK(BM_Decode)
    ->Args({0, 16})
    ->Args({0, 50})
    ->Args({1, 16})
    ->Args({1, 50})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();

}  // namespace

int main(int argc, char** argv) {
  trajcat::tune_malloc_for_large_buffers();  // as the trajcat programs do
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
