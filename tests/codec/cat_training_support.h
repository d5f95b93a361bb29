#pragma once
// End to end: the tiny CAT model learns to reconstruct smooth trajectories recorded at random
// rates in [10, 50] Hz, judged against the best per-chunk polynomial fits of the same chunks.
//
// Data: 1 s chunks, D = 3, a_d(t) = c_d + Σ_{k<2} A_dk sin(2π f_dk t + φ_dk), f ∈ [0.2, 1] Hz,
// A ∈ [−0.6, 0.6], c ∈ [−0.3, 0.3] (per-element variance ≈ 0.15). Chunks of a batch have
// different rates, so they are padded to 50 steps with a mask. Reference points on this
// distribution (exact least squares per chunk and dimension, per-element MSE): constant 0.081,
// straight line 0.030, quadratic 0.0062, cubic 0.0008. K·D_z = 4·3 = 12 latent numbers per chunk
// is a cubic's budget; unit-RMS latents (latent_norm = rms) keep K·(D_z − 1) = 8 of them.
//
// Training: AdamW, 50 warmup steps then cosine decay to 10 %, gradient clipping at 1, batch 32,
// 700 steps. Measured (Release, 1 thread, shared 2-core machine): about 20 s per test; seeds
// 1, 2, 3, 7 reach 0.0006–0.0065 without latent normalization and ≈ 0.020–0.021 with rms.
// One thread: these tensors are too small to gain from a second one, and with the two cores
// shared (ctest -j2, builds) two OpenMP threads made a step 5–10× slower.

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
constexpr int64_t kMaxSteps = 50;  // 1 s at the highest rate, 50 Hz
constexpr int64_t kTerms = 2;
constexpr int64_t kTrainSteps = 700;
constexpr int64_t kBatch = 32;
constexpr double kLearningRate = 5e-3;

struct Chunks {
  at::Tensor actions;  // [B, 50, D], zero past each chunk's end
  at::Tensor fs;       // [B] in [10, 50] Hz
  at::Tensor mask;     // [B, 50] bool, true for the round(fs) real steps
  at::Tensor seconds;  // [B, 50] t / fs
};

Chunks make_chunks(int64_t B) {
  Chunks c;
  c.fs = at::rand({B}) * 40 + 10;
  at::Tensor steps = at::arange(kMaxSteps, at::kFloat).unsqueeze(0);
  c.seconds = steps / c.fs.unsqueeze(1);
  c.mask = steps < c.fs.round().unsqueeze(1);
  at::Tensor freq = at::rand({B, 1, kD, kTerms}) * 0.8 + 0.2;
  at::Tensor amp = (at::rand({B, 1, kD, kTerms}) * 2 - 1) * 0.6;
  at::Tensor phase = at::rand({B, 1, kD, kTerms}) * 2 * M_PI;
  at::Tensor offset = (at::rand({B, 1, kD}) * 2 - 1) * 0.3;
  at::Tensor waves = amp * at::sin(2 * M_PI * freq * c.seconds.view({B, kMaxSteps, 1, 1}) + phase);
  c.actions = (offset + waves.sum(-1)) * c.mask.unsqueeze(-1);
  return c;
}

/// Per-element MSE of the best polynomial of `degree` in t fitted to each chunk and dimension
/// over its real steps (padded rows are zeroed, so they do not constrain the fit).
double polynomial_fit_mse(const Chunks& c, int64_t degree) {
  at::Tensor weight = c.mask.to(at::kDouble).unsqueeze(-1);  // [B, 50, 1]
  std::vector<at::Tensor> powers;
  for (int64_t p = 0; p <= degree; ++p) powers.push_back(c.seconds.to(at::kDouble).pow(p));
  at::Tensor basis = at::stack(powers, -1) * weight;  // [B, 50, p]
  at::Tensor target = c.actions.to(at::kDouble) * weight;
  at::Tensor coef = std::get<0>(at::linalg_lstsq(basis, target));
  at::Tensor residual = (at::matmul(basis, coef) - target) * weight;
  return residual.pow(2).sum().item<double>() / (weight.sum().item<double>() * kD);
}

struct Result {
  double mse = 0;       // per-element validation MSE of the model
  double line_mse = 0;  // per-element MSE of the best straight line per chunk
};

Result train_and_validate(const CatConfig& config, uint64_t seed) {
  at::set_num_threads(1);
  torch::manual_seed(seed);
  Chunks val = make_chunks(256);
  CatModel model(config);
  const auto start = std::chrono::steady_clock::now();
  testing_loop::train_tiny(model, kTrainSteps, kLearningRate, [&](int64_t step) {
    Chunks batch = make_chunks(kBatch);
    CatOutput out = model->forward(batch.actions, batch.fs, batch.mask);
    CatLoss loss = cat_loss(config, out.reconstruction, out.latents, batch.actions, batch.mask);
    if (step % 100 == 0 || step == kTrainSteps - 1) {
      std::printf("step %ld reconstruction %.4f dispersive %.4f\n", step,
                  loss.reconstruction.item<double>(), loss.dispersive.item<double>());
    }
    return loss.total;
  });
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  torch::NoGradGuard no_grad;
  CatOutput out = model->forward(val.actions, val.fs, val.mask);
  Result r;
  r.mse = reconstruction_loss(out.reconstruction, val.actions, val.mask).item<double>() / kD;
  r.line_mse = polynomial_fit_mse(val, 1);
  std::printf(
      "trained %ld steps in %.1f s; validation MSE per element %.5f (best line %.5f, "
      "quadratic %.5f, cubic %.5f)\n",
      kTrainSteps, seconds, r.mse, r.line_mse, polynomial_fit_mse(val, 2),
      polynomial_fit_mse(val, 3));
  return r;
}

CatConfig tiny_config() {
  CatConfig config = CatConfig::preset("tiny");
  config.action_dim = kD;
  return config;
}

}  // namespace
}  // namespace trajcat::codec
