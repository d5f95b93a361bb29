#pragma once
/// The one flow-matching backbone every representation shares (DESIGN.md §5). Token sequence:
///   [one token per observation stream (an MLP each) | one per camera (image_encoder.h) |
///    task token | τ token | L target tokens]
/// with an embedding of log(fs) added to every token and the τ embedding also added to every
/// target token. Target tokens are Linear(D_t → d) of x_τ plus a position embedding: for "raw"
/// the continuous time t / fs of step t (sinusoidal features → MLP, so any rate works), for
/// "cat" a learned embedding of the latent index. A pre-norm transformer with full attention,
/// then RMSNorm → Linear(d → D_t) on the target tokens gives the velocity.
///
/// "fast" and "vq" policies use the same observation, task and rate tokens and the same
/// transformer as an autoregressive head instead: [prefix | start token | stream so far], each
/// stream token an embedding of its id plus a learned position embedding, a causal mask on the
/// stream (the prefix attends to itself), and RMSNorm → Linear(d → V + 1) logits over the next
/// token (the codec's V ids and the stop token). Ids: codec tokens 0 .. V − 1, stop = V,
/// start = V + 1.
#include <vector>

#include <torch/nn/module.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/embedding.h>
#include <torch/nn/modules/linear.h>
#include <torch/nn/pimpl.h>

#include "trajcat/nn/rms_norm.h"
#include "trajcat/nn/sinusoidal.h"
#include "trajcat/nn/transformer.h"
#include "trajcat/policy/image_encoder.h"
#include "trajcat/policy/policy_config.h"

namespace trajcat::policy {

/// The parts of the input that stay the same through the Euler steps of one sample (computed
/// once by PolicyNet::condition): observation and task tokens, the target tokens' position
/// embeddings and the rate embedding.
struct PolicyConditioning {
  torch::Tensor prefix;  ///< [B, streams + cameras + 1, d]: streams, cameras, then the task
  torch::Tensor target_position;  ///< [B or 1, L, d]
  torch::Tensor rate;             ///< [B, 1, d], added to every token
  int64_t batch = 0;
  int64_t length = 0;  ///< L
};

class PolicyNetImpl : public torch::nn::Module {
 public:
  explicit PolicyNetImpl(const PolicyConfig& config);

  /// obs [B, input_dim] (normalized streams concatenated in config order, then each camera's
  /// crop in [0, 1]: PolicyConfig::input_dim), task [B] int64,
  /// fs [B] Hz, x_tau [B, L, D_t], tau [B] → velocity [B, L, D_t]. L is target_tokens for
  /// "cat"; for "raw" any L (step t at time t / fs).
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& task,
                        const torch::Tensor& fs, const torch::Tensor& x_tau,
                        const torch::Tensor& tau);

  /// The x_τ-independent part of forward for L target tokens (same argument rules).
  PolicyConditioning condition(const torch::Tensor& obs, const torch::Tensor& task,
                               const torch::Tensor& fs, int64_t length);
  /// forward with a prepared conditioning: x_tau [B, L, D_t], tau [B] → velocity [B, L, D_t].
  torch::Tensor forward(const PolicyConditioning& conditioning, const torch::Tensor& x_tau,
                        const torch::Tensor& tau);

  /// fast / vq: next-token logits. tokens [B, T] int64, the start token then the stream so far
  /// (1 ≤ T ≤ target_tokens); obs, task and fs as forward → logits [B, T, V + 1], row i the
  /// distribution of the token after input i. Throws trajcat::Error for a flow policy.
  torch::Tensor token_logits(const torch::Tensor& obs, const torch::Tensor& task,
                             const torch::Tensor& fs, const torch::Tensor& tokens);
  int64_t stop_token() const { return config_.vocab_size; }
  int64_t start_token() const { return config_.vocab_size + 1; }

  const PolicyConfig& config() const { return config_; }
  /// The encoder of config().cameras[i] (i < cameras.size()).
  ImageEncoder& image_encoder(size_t i) { return image_encoders_.at(i); }

 private:
  /// The observation, camera and task tokens [B, streams + cameras + 1, d] (checks obs, task
  /// and fs).
  torch::Tensor prefix_tokens(const torch::Tensor& obs, const torch::Tensor& task,
                              const torch::Tensor& fs);

  PolicyConfig config_;
  std::vector<torch::nn::Sequential> obs_mlps_;
  std::vector<ImageEncoder> image_encoders_;  ///< one per camera
  torch::nn::Embedding task_embedding_{nullptr};
  nn::SinusoidalEmbedding tau_embedding_{nullptr};
  nn::SinusoidalEmbedding rate_embedding_{nullptr};
  nn::SinusoidalEmbedding time_embedding_{nullptr};  ///< raw: t / fs seconds
  torch::nn::Embedding index_embedding_{nullptr};    ///< cat: latent index; fast/vq: position
  torch::nn::Embedding token_embedding_{nullptr};    ///< fast/vq: token id
  torch::nn::Linear target_projection_{nullptr};
  nn::Transformer transformer_{nullptr};
  nn::RMSNorm output_norm_{nullptr};
  torch::nn::Linear output_head_{nullptr};
};
TORCH_MODULE(PolicyNet);

}  // namespace trajcat::policy
