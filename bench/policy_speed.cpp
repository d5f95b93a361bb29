// trajcat_policy_speed: the flow-matching policy network's training step and batch-1 act latency
// on synthetic inputs, the same computation train-policy and Policy::act run:
//   build/bench/trajcat_policy_speed [--preset base] [--repr cat|raw] [--batch 64] [--threads 2]
//                                    [--cameras 0] [--image-size 84]
// cat: K = 4 latent tokens of D_z = 7; raw: 16 steps × 7 (a 1 s window at 16 Hz). Observations:
// three streams (eef_pos 3, eef_quat 4, gripper 2), one task; with --cameras N also N cameras of
// image-size² RGB seen through 90 % random crops (train-policy's default), which adds
// images_per_s (training) to the report. Training step = loss
// ‖v − u‖², backward, gradient clipping, AdamW; act = sample_steps (10) Euler steps of the
// network at batch 1 under InferenceMode (Policy::act, without the representation's decode).
// Prints one JSON object.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include <ATen/ATen.h>
#include <ATen/CPUGeneratorImpl.h>
#include <ATen/Parallel.h>
#include <c10/core/InferenceMode.h>
#include <torch/types.h>
#include <nlohmann/json.hpp>

#include <torch/optim/adamw.h>

#ifdef TRAJCAT_POLICY_CONDITIONING
#include "trajcat/core/malloc_tuning.h"
#include "trajcat/nn/adamw_step.h"
#include "trajcat/nn/inference_threads.h"
#include "trajcat/nn/trainer_scaffold.h"
#endif
#include "trajcat/policy/flow_matching.h"
#include "trajcat/policy/policy_model.h"

namespace {

using namespace trajcat::policy;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

PolicyConfig make_config(const std::string& preset, const std::string& repr, int64_t cameras,
                         int64_t image_size) {
  PolicyConfig c = PolicyConfig::preset(preset);
  for (int64_t i = 0; i < cameras; ++i) {
    c.cameras.push_back({"camera" + std::to_string(i) + "_image", image_size, image_size, 3});
  }
  if (cameras > 0) c.image_crop = static_cast<int64_t>(std::lround(0.9 * image_size));
  c.representation = repr;
  c.obs = {{"eef_pos", 3}, {"eef_quat", 4}, {"gripper", 2}};
  c.tasks = {"lift"};
  c.action_dim = 7;
  c.window_s = 1.0;
  c.rates = {16.0};
  c.target_tokens = repr == "cat" ? 4 : 16;
  c.target_dim = 7;
  c.validate();
  return c;
}

struct Args {
  std::string preset = "base", repr = "cat";
  int64_t batch = 64, steps = 20, iters = 30, cameras = 0, image_size = 84;
  int threads = 2;
};

/// "--key value" pairs; exits with status 2 on an unknown key.
Args parse_args(int argc, char** argv) {
  Args a;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string key = argv[i], value = argv[i + 1];
    if (key == "--preset")
      a.preset = value;
    else if (key == "--repr")
      a.repr = value;
    else if (key == "--batch")
      a.batch = std::stoll(value);
    else if (key == "--threads")
      a.threads = std::stoi(value);
    else if (key == "--steps")
      a.steps = std::stoll(value);
    else if (key == "--iters")
      a.iters = std::stoll(value);
    else if (key == "--cameras")
      a.cameras = std::stoll(value);
    else if (key == "--image-size")
      a.image_size = std::stoll(value);
    else {
      std::fprintf(stderr, "trajcat_policy_speed: unknown argument %s\n", key.c_str());
      std::exit(2);
    }
  }
  return a;
}

}  // namespace

int main(int argc, char** argv) {
  trajcat::tune_malloc_for_large_buffers();  // as the trajcat programs do
  const Args args = parse_args(argc, argv);
  const std::string& preset = args.preset;
  const std::string& repr = args.repr;
  const int64_t batch = args.batch, steps = args.steps, iters = args.iters;
  const int64_t cameras = args.cameras, image_size = args.image_size;
  const int threads = args.threads;
  at::set_num_threads(threads);
  torch::manual_seed(0);
  const PolicyConfig config = make_config(preset, repr, cameras, image_size);
  PolicyNet model(config);
  torch::optim::AdamW optimizer(model->parameters(), torch::optim::AdamWOptions(1e-4));
  at::Generator gen = at::detail::createCPUGenerator(1);
  at::Tensor obs = at::rand({batch, config.input_dim()});  // pixels in [0, 1]
  obs.narrow(1, 0, config.obs_dim()).normal_();
  const at::Tensor task = at::zeros({batch}, at::kLong);
  const at::Tensor fs = at::full({batch}, 16.0);
  const at::Tensor x = at::randn({batch, config.target_tokens, config.target_dim});

  auto step = [&] {
    const at::Tensor noise = at::randn(x.sizes(), gen, at::kFloat);
    const at::Tensor tau = sample_tau(batch, config.flow, gen);
    const at::Tensor v = model->forward(obs, task, fs, interpolate(x, noise, tau), tau);
    const at::Tensor loss = (v - velocity_target(x, noise)).pow(2).mean();
    trajcat::nn::clear_gradients(optimizer);
    loss.backward();
    trajcat::nn::clip_and_step(optimizer, 1.0);
  };
  for (int i = 0; i < 3; ++i) step();
  Clock::time_point t0 = Clock::now();
  for (int64_t i = 0; i < steps; ++i) step();
  const double step_s = seconds_since(t0) / static_cast<double>(steps);

  model->eval();
  c10::InferenceMode inference;
  const at::Tensor o1 = obs.narrow(0, 0, 1), t1 = task.narrow(0, 0, 1), f1 = fs.narrow(0, 0, 1);
  auto act = [&] {
    const at::Tensor noise =
        at::randn({1, config.target_tokens, config.target_dim}, gen, at::kFloat);
#ifdef TRAJCAT_POLICY_CONDITIONING  // as Policy::act: the x_τ-independent part once per sample
    trajcat::nn::InferenceThreads threads(trajcat::nn::product_flops(
        static_cast<int64_t>(config.obs.size() + config.cameras.size()) + 2 + config.target_tokens,
        config.d_model, std::max<int64_t>(3, config.ffn_mult) * config.d_model));
    const PolicyConditioning c = model->condition(o1, t1, f1, config.target_tokens);
    return euler_sample([&](const at::Tensor& x_tau,
                            const at::Tensor& tau) { return model->forward(c, x_tau, tau); },
                        noise, config.flow.sample_steps);
#else  // older builds (before/after comparisons): the whole network per Euler step
    return euler_sample(
        [&](const at::Tensor& x_tau, const at::Tensor& tau) {
          return model->forward(o1, t1, f1, x_tau, tau);
        },
        noise, config.flow.sample_steps);
#endif
  };
  for (int i = 0; i < 3; ++i) act();
  t0 = Clock::now();
  for (int64_t i = 0; i < iters; ++i) act();
  const double act_s = seconds_since(t0) / static_cast<double>(iters);
  int64_t params = 0;
  for (const auto& p : model->parameters()) params += p.numel();
  nlohmann::json out = {{"impl", "trajcat-policy"},
                        {"preset", preset},
                        {"repr", repr},
                        {"batch", batch},
                        {"threads", threads},
                        {"params", params},
                        {"step_s", step_s},
                        {"samples_per_s", static_cast<double>(batch) / step_s},
                        {"act_b1_ms", act_s * 1e3},
                        {"cameras", cameras},
                        {"image_size", image_size},
                        {"images_per_s", static_cast<double>(batch * cameras) / step_s},
                        {"sample_steps", config.flow.sample_steps}};
  std::printf("%s\n", out.dump().c_str());
  return 0;
}
