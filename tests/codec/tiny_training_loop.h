#pragma once
// The optimizer loop of the tiny-model CAT training tests (cat_training_support.h,
// cat_timestamps_longtest.cpp): AdamW with weight decay 1e-4, 50 warmup steps then cosine to a
// tenth of `lr`, gradients clipped at 1. `loss_at(step)` builds the step's batch and returns
// its loss.
#include <cstdint>

#include <torch/nn/utils/clip_grad.h>
#include <torch/optim/adamw.h>

#include "trajcat/codec/cat_model.h"
#include "trajcat/nn/lr_schedule.h"
#include "trajcat/nn/trainer_scaffold.h"

namespace trajcat::codec::testing_loop {

template <class LossAt>
void train_tiny(CatModel& model, int64_t steps, double lr, LossAt&& loss_at) {
  torch::optim::AdamW optimizer(model->parameters(),
                                torch::optim::AdamWOptions(lr).weight_decay(1e-4));
  for (int64_t step = 0; step < steps; ++step) {
    nn::set_learning_rate(optimizer, nn::warmup_cosine_lr(step, steps, 50, lr, 0.1 * lr));
    at::Tensor loss = loss_at(step);
    optimizer.zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(model->parameters(), 1.0);
    optimizer.step();
  }
}

}  // namespace trajcat::codec::testing_loop
