#include "trajcat/policy/policy_model.h"

#include <cmath>

#include <ATen/ATen.h>
#include <fmt/ranges.h>
#include <torch/nn/modules/activation.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/linear.h"

namespace trajcat::policy {

PolicyNetImpl::PolicyNetImpl(const PolicyConfig& config) : config_(config) {
  config_.validate();
  const int64_t d = config_.d_model;
  for (size_t i = 0; i < config_.obs.size(); ++i) {
    torch::nn::Sequential mlp(torch::nn::Linear(config_.obs[i].dim, d), torch::nn::GELU(),
                              torch::nn::Linear(d, d));
    obs_mlps_.push_back(register_module("obs_" + std::to_string(i), mlp));
  }
  for (size_t i = 0; i < config_.cameras.size(); ++i) {
    ImageEncoderOptions options;
    options.crop = config_.crop_of(config_.cameras[i]);
    options.channels = config_.cameras[i].channels;
    options.features = config_.image_features;
    options.d_model = d;
    image_encoders_.push_back(
        register_module("camera_" + std::to_string(i), ImageEncoder(options)));
  }
  task_embedding_ = register_module(
      "task_embedding", torch::nn::Embedding(static_cast<int64_t>(config_.tasks.size()), d));
  const bool tokens = config_.autoregressive();
  if (!tokens) {
    // τ in [0, 1]: periods from 4 down to 1/1000.
    tau_embedding_ = register_module(
        "tau_embedding", nn::SinusoidalEmbedding(
                             nn::SinusoidalEmbeddingOptions(32, d).min_period(1e-3).max_period(4)));
  }
  // log(fs): rates 1–1000 Hz span log values 0–7.
  rate_embedding_ = register_module(
      "rate_embedding", nn::SinusoidalEmbedding(
                            nn::SinusoidalEmbeddingOptions(16, d).min_period(0.5).max_period(50)));
  if (config_.representation == "raw") {
    time_embedding_ = register_module(
        "time_embedding",
        nn::SinusoidalEmbedding(nn::SinusoidalEmbeddingOptions(32, d).min_period(0.01).max_period(
            8 * config_.window_s)));
  } else {
    index_embedding_ =
        register_module("index_embedding", torch::nn::Embedding(config_.target_tokens, d));
  }
  if (tokens) {
    token_embedding_ =
        register_module("token_embedding", torch::nn::Embedding(config_.vocab_size + 2, d));
  } else {
    target_projection_ =
        register_module("target_projection", torch::nn::Linear(config_.target_dim, d));
  }
  transformer_ = register_module(
      "transformer",
      nn::Transformer(
          nn::TransformerOptions(d, config_.heads, config_.layers).ffn_mult(config_.ffn_mult)));
  output_norm_ = register_module("output_norm", nn::RMSNorm(d));
  output_head_ = register_module(
      "output_head", torch::nn::Linear(d, tokens ? config_.vocab_size + 1 : config_.target_dim));
}

torch::Tensor PolicyNetImpl::forward(const torch::Tensor& obs, const torch::Tensor& task,
                                     const torch::Tensor& fs, const torch::Tensor& x_tau,
                                     const torch::Tensor& tau) {
  TRAJCAT_CHECK(x_tau.dim() == 3 && x_tau.size(2) == config_.target_dim,
                "policy: x_tau must be [B, L, {}]", config_.target_dim);
  TRAJCAT_CHECK(obs.dim() == 2 && obs.size(0) == x_tau.size(0),
                "policy: observation must be [{}, {}], got {}", x_tau.size(0), config_.input_dim(),
                obs.sizes().vec());
  return forward(condition(obs, task, fs, x_tau.size(1)), x_tau, tau);
}

torch::Tensor PolicyNetImpl::prefix_tokens(const torch::Tensor& obs, const torch::Tensor& task,
                                           const torch::Tensor& fs) {
  const int64_t B = obs.dim() == 2 ? obs.size(0) : -1;
  TRAJCAT_CHECK(obs.dim() == 2 && obs.size(1) == config_.input_dim(),
                "policy: observation must be [B, {}], got {}", config_.input_dim(),
                obs.sizes().vec());
  TRAJCAT_CHECK(task.numel() == B && fs.numel() == B, "policy: task and fs need {} entries", B);
  std::vector<torch::Tensor> tokens;
  int64_t offset = 0;
  for (size_t i = 0; i < obs_mlps_.size(); ++i) {
    const int64_t k = config_.obs[i].dim;
    tokens.push_back(obs_mlps_[i]->forward(obs.narrow(1, offset, k)).unsqueeze(1));
    offset += k;
  }
  for (size_t i = 0; i < image_encoders_.size(); ++i) {
    const CameraStream& camera = config_.cameras[i];
    const int64_t k = config_.crop_of(camera) * config_.crop_of(camera) * camera.channels;
    tokens.push_back(image_encoders_[i]->forward(obs.narrow(1, offset, k)).unsqueeze(1));
    offset += k;
  }
  tokens.push_back(task_embedding_->forward(task.to(at::kLong)).unsqueeze(1));
  return at::cat(tokens, 1);
}

PolicyConditioning PolicyNetImpl::condition(const torch::Tensor& obs, const torch::Tensor& task,
                                            const torch::Tensor& fs, int64_t length) {
  TRAJCAT_CHECK(!config_.autoregressive(),
                "policy: a {} policy predicts tokens (token_logits), not a flow",
                config_.representation);
  const int64_t L = length;
  TRAJCAT_CHECK(L >= 1 && (config_.representation == "raw" || L == config_.target_tokens),
                "policy: {} target tokens, the model predicts {}", L, config_.target_tokens);
  PolicyConditioning c;
  c.prefix = prefix_tokens(obs, task, fs);
  const int64_t B = c.prefix.size(0);
  c.batch = B;
  c.length = L;
  if (config_.representation == "raw") {
    const auto steps = at::arange(L, obs.options().dtype(at::kFloat)).unsqueeze(0);  // [1, L]
    const auto times = steps / fs.to(at::kFloat).reshape({B, 1});  // [B, L] seconds
    c.target_position = time_embedding_->forward(times);
  } else {
    c.target_position = index_embedding_->weight.unsqueeze(0);
  }
  c.rate = rate_embedding_->forward(at::log(fs.to(at::kFloat))).unsqueeze(1);
  return c;
}

torch::Tensor PolicyNetImpl::token_logits(const torch::Tensor& obs, const torch::Tensor& task,
                                          const torch::Tensor& fs, const torch::Tensor& tokens) {
  TRAJCAT_CHECK(config_.autoregressive(), "policy: a {} policy has no token head",
                config_.representation);
  const torch::Tensor prefix = prefix_tokens(obs, task, fs);
  const int64_t B = prefix.size(0), P = prefix.size(1);
  TRAJCAT_CHECK(tokens.dim() == 2 && tokens.size(0) == B && tokens.size(1) >= 1 &&
                    tokens.size(1) <= config_.target_tokens,
                "policy: tokens must be [{}, 1..{}], got {}", B, config_.target_tokens,
                tokens.sizes().vec());
  const int64_t T = tokens.size(1);
  const torch::Tensor ids = tokens.to(at::kLong);
  TRAJCAT_CHECK(ids.min().item<int64_t>() >= 0 && ids.max().item<int64_t>() <= start_token(),
                "policy: token ids must be in [0, {}]", start_token());
  const torch::Tensor stream =
      token_embedding_->forward(ids) + index_embedding_->weight.narrow(0, 0, T).unsqueeze(0);
  const torch::Tensor rate = rate_embedding_->forward(at::log(fs.to(at::kFloat))).unsqueeze(1);
  // Causal on the stream; the prefix sees itself only, every stream token sees the prefix.
  torch::Tensor mask = at::ones({P + T, P + T}, prefix.options().dtype(at::kBool)).tril();
  mask.narrow(0, 0, P).narrow(1, 0, P).fill_(true);
  const torch::Tensor x =
      transformer_->forward_rows(at::cat({prefix, stream}, 1) + rate, P, T, mask.unsqueeze(0));
  return nn::linear(output_head_, output_norm_->forward(x));
}

torch::Tensor PolicyNetImpl::forward(const PolicyConditioning& c, const torch::Tensor& x_tau,
                                     const torch::Tensor& tau) {
  const int64_t B = c.batch, L = c.length;
  TRAJCAT_CHECK(x_tau.dim() == 3 && x_tau.size(0) == B && x_tau.size(1) == L &&
                    x_tau.size(2) == config_.target_dim,
                "policy: x_tau must be [{}, {}, {}], got {}", B, L, config_.target_dim,
                x_tau.sizes().vec());
  TRAJCAT_CHECK(tau.numel() == B, "policy: tau needs {} entries", B);
  const torch::Tensor tau_emb = tau_embedding_->forward(tau.to(at::kFloat)).unsqueeze(1);
  const torch::Tensor target = nn::linear(target_projection_, x_tau) + tau_emb + c.target_position;
  torch::Tensor x = at::cat({c.prefix, tau_emb, target}, 1);
  const int64_t prefix = c.prefix.size(1) + 1;
  x = transformer_->forward_rows(x + c.rate, prefix, L);  // the targets' outputs only
  return nn::linear(output_head_, output_norm_->forward(x));
}

}  // namespace trajcat::policy
