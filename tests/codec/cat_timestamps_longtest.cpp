// A tiny CAT trained on jittered windows at their actual times reconstructs jittered windows
// it has not seen, decoded at their recorded times (decode_at), close to the analytic signal.
//
// Data: 1 s windows at nominal rates in [10, 50] Hz whose steps are 1/fs scaled by a factor in
// [0.2, 1.8] (the relative jitter of a 1 kHz log with 0.2–1.8 ms steps), D = 3 smooth signals
// a_d(t) = c_d + Σ_{k<2} A_dk sin(2π f_dk t + φ_dk) sampled at the jittered times (the
// distribution of cat_training_longtest.cpp). Judged against the best straight line per window and
// dimension, fitted at the same times, and against the same model fed the same samples as if
// they were uniform (encode without times), which places every step at the wrong time.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include <ATen/ATen.h>

#include "tiny_training_loop.h"
#include "trajcat/codec/cat_loss.h"
#include "trajcat/codec/cat_model.h"

namespace trajcat::codec {
namespace {

constexpr int64_t kD = 3;
constexpr int64_t kMaxSteps = 50;
constexpr int64_t kTerms = 2;
constexpr int64_t kTrainSteps = 700;
constexpr int64_t kBatch = 32;
constexpr double kLearningRate = 5e-3;

struct Windows {
  at::Tensor actions;  // [B, 50, D], zero past each window's end
  at::Tensor fs;       // [B] nominal rate in [10, 50] Hz
  at::Tensor mask;     // [B, 50] bool, true for the round(fs) real steps
  at::Tensor times;    // [B, 50] jittered step times, seconds
};

Windows make_windows(int64_t B) {
  Windows w;
  w.fs = at::rand({B}) * 40 + 10;
  at::Tensor steps = at::arange(kMaxSteps, at::kFloat).unsqueeze(0);
  w.mask = steps < w.fs.round().unsqueeze(1);
  at::Tensor dt = (at::rand({B, kMaxSteps}) * 1.6 + 0.2) / w.fs.unsqueeze(1);
  dt.select(1, 0).zero_();
  w.times = dt.cumsum(1);
  at::Tensor freq = at::rand({B, 1, kD, kTerms}) * 0.8 + 0.2;
  at::Tensor amp = (at::rand({B, 1, kD, kTerms}) * 2 - 1) * 0.6;
  at::Tensor phase = at::rand({B, 1, kD, kTerms}) * 2 * M_PI;
  at::Tensor offset = (at::rand({B, 1, kD}) * 2 - 1) * 0.3;
  at::Tensor waves = amp * at::sin(2 * M_PI * freq * w.times.view({B, kMaxSteps, 1, 1}) + phase);
  w.actions = (offset + waves.sum(-1)) * w.mask.unsqueeze(-1);
  return w;
}

/// Per-element MSE of the best straight line in time per window and dimension.
double line_fit_mse(const Windows& w) {
  at::Tensor weight = w.mask.to(at::kDouble).unsqueeze(-1);
  at::Tensor t = w.times.to(at::kDouble);
  at::Tensor basis = at::stack({at::ones_like(t), t}, -1) * weight;
  at::Tensor target = w.actions.to(at::kDouble) * weight;
  at::Tensor coef = std::get<0>(at::linalg_lstsq(basis, target));
  at::Tensor residual = (at::matmul(basis, coef) - target) * weight;
  return residual.pow(2).sum().item<double>() / (weight.sum().item<double>() * kD);
}

TEST(CatTimestampsTrainingTest, JitteredWindowsDecodeCloseToTheSignal) {
  at::set_num_threads(1);
  torch::manual_seed(7);
  CatConfig config = CatConfig::preset("tiny");
  config.action_dim = kD;
  CatModel model(config);
  const auto start = std::chrono::steady_clock::now();
  testing_loop::train_tiny(model, kTrainSteps, kLearningRate, [&](int64_t) {
    Windows batch = make_windows(kBatch);
    CatOutput out = model->forward(batch.actions, batch.fs, batch.mask, batch.times);
    return cat_loss(config, out.reconstruction, out.latents, batch.actions, batch.mask).total;
  });
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  torch::NoGradGuard no_grad;
  model->eval();
  Windows val = make_windows(256);
  at::Tensor z = model->encode_at(val.actions, val.times, val.fs, val.mask);
  at::Tensor timed = model->decode_at(z, val.times, val.fs);
  at::Tensor as_uniform =
      model->decode_at(model->encode(val.actions, val.fs, val.mask), val.times, val.fs);
  const double mse = reconstruction_loss(timed, val.actions, val.mask).item<double>() / kD;
  const double uniform_mse =
      reconstruction_loss(as_uniform, val.actions, val.mask).item<double>() / kD;
  const double line = line_fit_mse(val);
  std::printf(
      "trained %ld steps in %.1f s; held-out MSE per element at the real times %.5f, same "
      "samples encoded as uniform %.5f, best line %.5f\n",
      kTrainSteps, seconds, mse, uniform_mse, line);
  EXPECT_LT(mse, 0.85 * line);
  EXPECT_LT(mse, uniform_mse);
}

}  // namespace
}  // namespace trajcat::codec
