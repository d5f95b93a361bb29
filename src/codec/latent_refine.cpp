#include "trajcat/codec/latent_refine.h"

#include <cmath>

#include <c10/core/InferenceMode.h>
#include <torch/autograd.h>
#include <torch/optim/adam.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/shape.h"

namespace trajcat::codec {
namespace {

constexpr double kLatentEps = 1e-6;  // as the encoder's unit-RMS projection

/// Squared reconstruction error per window [B] over its real steps.
torch::Tensor window_error(CatModel& model, const torch::Tensor& z, const torch::Tensor& targets,
                           const torch::Tensor& fs, const torch::Tensor& real,
                           const torch::Tensor& timestamps) {
  const int64_t n = targets.size(1);
  torch::Tensor recon =
      timestamps.defined() ? model->decode_at(z, timestamps, fs) : model->decode(z, fs, n);
  return ((recon - targets).pow(2) * real).sum({1, 2});
}

torch::Tensor project(const torch::Tensor& z, bool unit_rms) {
  return unit_rms ? z * torch::rsqrt(z.pow(2).mean(-1, /*keepdim=*/true) + kLatentEps) : z;
}

}  // namespace

void LatentRefineOptions::validate() const {
  TRAJCAT_CHECK(steps >= 0, "latent refinement: steps {} < 0", steps);
  TRAJCAT_CHECK(std::isfinite(lr) && lr > 0, "latent refinement: lr {} must be positive", lr);
}

torch::Tensor refine_latents(CatModel& model, const torch::Tensor& latents,
                             const torch::Tensor& targets, const torch::Tensor& fs,
                             const torch::Tensor& mask, const torch::Tensor& timestamps,
                             const LatentRefineOptions& options) {
  options.validate();
  TRAJCAT_CHECK(latents.dim() == 3 && targets.dim() == 3 && latents.size(0) == targets.size(0),
                "latent refinement: latents {} and targets {} must be [B, K, D_z] and [B, N, D]",
                nn::shape_of(latents), nn::shape_of(targets));
  if (options.steps == 0) return latents.detach();
  // Normal tensors with autograd whatever the caller's mode (inputs made under InferenceMode
  // cannot be saved for backward, so everything used below is a copy made here).
  c10::InferenceMode normal(false);
  torch::AutoGradMode grad(true);
  const torch::Tensor x = targets.to(latents.device(), latents.scalar_type()).clone();
  torch::Tensor real = mask.defined() ? mask.to(x.device(), x.scalar_type()).unsqueeze(-1).clone()
                                      : torch::ones({x.size(0), x.size(1), 1}, x.options());
  TRAJCAT_CHECK(real.size(0) == x.size(0) && real.size(1) == x.size(1),
                "latent refinement: mask {} for targets {}", nn::shape_of(mask), nn::shape_of(x));
  const bool unit_rms = model->config().latent_norm == LatentNorm::kRms;
  // Evaluation i scores the latents after i Adam steps (i = 0: the encoder's) and, but for the
  // last, also gives the gradient of the next step: one decoder pass per evaluation.
  torch::Tensor free = latents.detach().clone().requires_grad_(true);
  torch::optim::Adam adam({free}, torch::optim::AdamOptions(options.lr));
  torch::Tensor best, best_error;
  for (int64_t step = 0; step <= options.steps; ++step) {
    const torch::Tensor candidate = project(free, unit_rms);
    const torch::Tensor error = window_error(model, candidate, x, fs, real, timestamps);
    {
      torch::NoGradGuard no_grad;
      if (step == 0) {
        best = candidate.detach().clone();
        best_error = error.detach().clone();
      } else {
        const torch::Tensor better = error.detach() < best_error;
        best = torch::where(better.view({-1, 1, 1}), candidate.detach(), best);
        best_error = torch::where(better, error.detach(), best_error);
      }
    }
    if (step == options.steps) break;
    // Only the latents' gradient: the model's weights and their .grad stay as they are.
    free.mutable_grad() = torch::autograd::grad({error.sum()}, {free})[0];
    adam.step();
  }
  return best.detach();
}

}  // namespace trajcat::codec
