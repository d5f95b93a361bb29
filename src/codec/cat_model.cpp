#include "trajcat/codec/cat_model.h"

#include <algorithm>
#include <cmath>
#include <optional>

#include <ATen/ATen.h>
#include <torch/nn/init.h>

#include "trajcat/codec/cat_masks.h"
#include "trajcat/core/error.h"
#include "trajcat/nn/inference_threads.h"
#include "trajcat/nn/linear.h"
#include "trajcat/nn/rotary.h"
#include "trajcat/nn/shape.h"

namespace trajcat::codec {

namespace {

// Sinusoidal embeddings (DESIGN.md §3; documented in docs/cat-model.md).
constexpr int64_t kEmbeddingFrequencies = 32;
// log(fs): 10 Hz vs 10.5 Hz differ by 0.049, which the 0.5-period feature turns into 0.6 rad.
constexpr double kFreqMinPeriod = 0.5;
constexpr double kFreqMaxPeriod = 50.0;
// Query time in seconds: from 50 ms (about the shortest F-RoPE period at time_scale 100) to
// 20 s (smooth across any window of a few seconds).
constexpr double kTimeMinPeriod = 0.05;
constexpr double kTimeMaxPeriod = 20.0;
constexpr double kInitStd = 0.02;
constexpr double kLatentEps = 1e-6;

nn::SinusoidalEmbedding make_embedding(int64_t d, double min_period, double max_period) {
  return nn::SinusoidalEmbedding(nn::SinusoidalEmbeddingOptions(kEmbeddingFrequencies, d)
                                     .min_period(min_period)
                                     .max_period(max_period));
}

nn::Transformer make_transformer(const CatConfig& c, int64_t layers) {
  return nn::Transformer(nn::TransformerOptions(c.d_model, c.heads, layers).ffn_mult(c.ffn_mult));
}

/// Embeddings of integer step indices steps [B or 1, N] → [B or 1, N, d].
torch::Tensor learned_positions(torch::nn::Embedding& table, const torch::Tensor& steps) {
  const int64_t length = table->options.num_embeddings();
  const int64_t max_step = steps.max().item<int64_t>();
  const int64_t min_step = steps.min().item<int64_t>();
  TRAJCAT_CHECK(min_step >= 0 && max_step < length,
                "CAT: learned positions cover steps 0..{} (max_length {}), got steps {}..{}",
                length - 1, length, min_step, max_step);
  return table(steps);
}

/// FLOPs of the largest matrix product for B sequences of `tokens` tokens (the FFN's or qkv's).
double largest_product(const CatConfig& c, int64_t B, int64_t tokens) {
  return nn::product_flops(B * tokens, c.d_model, std::max<int64_t>(3, c.ffn_mult) * c.d_model);
}

/// F-RoPE positions for [K latent tokens ; N action tokens at seconds [B, N]]: the latent tokens
/// are inactive (no rotation), or, with latent_span_s > 0, at (k + ½) / K · latent_span_s.
nn::RotaryPositions action_rotary(const CatConfig& config, const torch::Tensor& seconds) {
  const int64_t B = seconds.size(0);
  const int64_t K = config.num_latents;
  const int64_t N = seconds.size(1);
  const bool anchored = config.latent_span_s > 0;
  at::Tensor latent_seconds =
      anchored ? ((at::arange(K, seconds.options()) + 0.5) * (config.latent_span_s / K))
                     .unsqueeze(0)
                     .expand({B, K})
               : at::zeros({B, K}, seconds.options());
  nn::RotaryPositions rotary;
  rotary.seconds = at::cat({latent_seconds, seconds}, 1);
  at::TensorOptions bools = seconds.options().dtype(at::kBool);
  rotary.active = at::cat(
      {anchored ? at::ones({1, K}, bools) : at::zeros({1, K}, bools), at::ones({1, N}, bools)}, 1);
  rotary.options.time_scale(config.time_scale).base(config.rope_base);
  return rotary;
}

}  // namespace

CatModelImpl::CatModelImpl(const CatConfig& config) : config_(config) {
  config_.validate();
  const int64_t d = config_.d_model;
  const int64_t D = config_.action_dim;
  const int64_t K = config_.num_latents;
  const int64_t Dz = config_.resolved_latent_dim();
  const bool learned = config_.pos_encoding == PosEncoding::kLearned;

  action_in_ = register_module("action_in", torch::nn::Linear(D, d));
  registers_ = register_parameter("registers", torch::randn({K, d}) * kInitStd);
  if (learned) {
    encoder_positions_ =
        register_module("encoder_positions", torch::nn::Embedding(config_.max_length, d));
    torch::nn::init::normal_(encoder_positions_->weight, 0.0, kInitStd);
  }
  if (config_.freq_conditioning) {
    encoder_freq_ =
        register_module("encoder_freq", make_embedding(d, kFreqMinPeriod, kFreqMaxPeriod));
  }
  encoder_ = register_module("encoder", make_transformer(config_, config_.encoder_layers));
  encoder_norm_ = register_module("encoder_norm", nn::RMSNorm(d));
  to_latent_ = register_module("to_latent", torch::nn::Linear(d, Dz));

  from_latent_ = register_module("from_latent", torch::nn::Linear(Dz, d));
  latent_slots_ = register_parameter("latent_slots", torch::randn({K, d}) * kInitStd);
  query_ = register_parameter("query", torch::randn({d}) * kInitStd);
  if (config_.query_time_embedding) {
    query_time_ = register_module("query_time", make_embedding(d, kTimeMinPeriod, kTimeMaxPeriod));
  }
  if (learned) {
    decoder_positions_ =
        register_module("decoder_positions", torch::nn::Embedding(config_.max_length, d));
    torch::nn::init::normal_(decoder_positions_->weight, 0.0, kInitStd);
  }
  if (config_.freq_conditioning) {
    decoder_freq_ =
        register_module("decoder_freq", make_embedding(d, kFreqMinPeriod, kFreqMaxPeriod));
  }
  decoder_ = register_module("decoder", make_transformer(config_, config_.decoder_layers));
  decoder_norm_ = register_module("decoder_norm", nn::RMSNorm(d));
  action_out_ = register_module("action_out", torch::nn::Linear(d, D));
}

torch::TensorOptions CatModelImpl::tensor_options() const { return registers_.options(); }

torch::Tensor CatModelImpl::check_fs(const torch::Tensor& fs, int64_t batch,
                                     const char* where) const {
  TRAJCAT_CHECK(fs.defined() && fs.dim() == 1 && fs.size(0) == batch,
                "CAT {}: fs must be [{}] (one rate per chunk), got {}", where, batch,
                nn::shape_of(fs));
  TRAJCAT_CHECK(
      fs.is_floating_point() || fs.scalar_type() == at::kLong || fs.scalar_type() == at::kInt,
      "CAT {}: fs must be a numeric tensor, got {}", where, c10::toString(fs.scalar_type()));
  at::Tensor rate = fs.to(tensor_options());
  // The check reads the values once on the host (a handful of tensor ops otherwise, which at
  // batch 1 cost as much as a small layer).
  at::Tensor host = rate.to(at::TensorOptions().dtype(at::kDouble).device(at::kCPU)).contiguous();
  const double* values = host.data_ptr<double>();
  for (int64_t i = 0; i < batch; ++i) {
    if (!(std::isfinite(values[i]) && values[i] > 0)) {
      fail("CAT {}: fs must be finite and > 0 Hz, got {} for chunk {}", where, values[i], i);
    }
  }
  return rate;
}

torch::Tensor CatModelImpl::encoder_seconds(const torch::Tensor& timestamps, int64_t batch,
                                            int64_t n, const torch::Tensor& rate) const {
  if (!timestamps.defined()) return nn::step_seconds(n, rate);
  TRAJCAT_CHECK(timestamps.dim() == 2 && timestamps.size(0) == batch && timestamps.size(1) == n,
                "CAT encode: timestamps must be [{}, {}] (seconds, like the actions), got {}",
                batch, n, nn::shape_of(timestamps));
  TRAJCAT_CHECK(timestamps.is_floating_point(), "CAT encode: timestamps must be floating, got {}",
                c10::toString(timestamps.scalar_type()));
  at::Tensor seconds = timestamps.to(tensor_options());
  TRAJCAT_CHECK(seconds.isfinite().all().item<bool>(),
                "CAT encode: timestamps must be finite seconds");
  return seconds - seconds.narrow(1, 0, 1);  // relative to each window's first step
}

torch::Tensor CatModelImpl::encode_at(const torch::Tensor& actions, const torch::Tensor& timestamps,
                                      const torch::Tensor& fs, const torch::Tensor& mask) {
  TRAJCAT_CHECK(timestamps.defined(), "CAT encode_at: timestamps are required");
  return encode(actions, fs, mask, timestamps);
}

torch::Tensor CatModelImpl::encode(const torch::Tensor& actions, const torch::Tensor& fs,
                                   const torch::Tensor& mask, const torch::Tensor& timestamps) {
  const int64_t D = config_.action_dim;
  const int64_t K = config_.num_latents;
  TRAJCAT_CHECK(actions.defined() && actions.dim() == 3 && actions.size(2) == D,
                "CAT encode: actions must be [B, N, {}], got {}", D, nn::shape_of(actions));
  TRAJCAT_CHECK(actions.is_floating_point(), "CAT encode: actions must be floating, got {}",
                c10::toString(actions.scalar_type()));
  const int64_t B = actions.size(0);
  const int64_t N = actions.size(1);
  TRAJCAT_CHECK(B >= 1 && N >= 1, "CAT encode: need at least one chunk and one step, got {}",
                nn::shape_of(actions));
  at::Tensor rate = check_fs(fs, B, "encode");
  std::optional<nn::InferenceThreads> threads;  // small inference calls: one thread
  if (!at::GradMode::is_enabled()) threads.emplace(largest_product(config_, B, K + N));
  at::Tensor attention_mask;  // undefined = full attention (no padded steps)
  if (mask.defined()) {
    TRAJCAT_CHECK(mask.dim() == 2 && mask.size(0) == B && mask.size(1) == N,
                  "CAT encode: mask must be [{}, {}] like the actions, got {}", B, N,
                  nn::shape_of(mask));
    at::Tensor valid = mask.to(tensor_options().dtype(at::kBool));
    if (!valid.all().item<bool>()) attention_mask = encoder_attention_mask(K, valid);
  }

  at::Tensor x = nn::linear(action_in_, actions.to(tensor_options()));  // [B, N, d]
  at::Tensor seconds = encoder_seconds(timestamps, B, N, rate);
  nn::RotaryPositions rotary;
  if (config_.pos_encoding == PosEncoding::kLearned) {
    at::Tensor steps = timestamps.defined()
                           ? (seconds * rate.unsqueeze(1)).round().to(at::kLong)
                           : at::arange(N, tensor_options().dtype(at::kLong)).unsqueeze(0);
    x = x + learned_positions(encoder_positions_, steps);
  }
  at::Tensor tokens = at::cat({registers_.unsqueeze(0).expand({B, K, -1}), x}, 1);
  if (config_.freq_conditioning) tokens = tokens + encoder_freq_(rate.log()).unsqueeze(1);
  if (config_.pos_encoding == PosEncoding::kFrope) rotary = action_rotary(config_, seconds);
  at::Tensor registers = encoder_->forward_rows(tokens, 0, K, attention_mask, rotary);
  at::Tensor z = nn::linear(to_latent_, encoder_norm_(registers));  // [B, K, D_z]
  if (config_.latent_norm == LatentNorm::kRms) {
    z = z * at::rsqrt(z.pow(2).mean(-1, /*keepdim=*/true) + kLatentEps);
  }
  return z;
}

torch::Tensor CatModelImpl::decode(const torch::Tensor& latents, const torch::Tensor& fs,
                                   int64_t n) {
  TRAJCAT_CHECK(n >= 1, "CAT decode: number of steps must be >= 1, got {}", n);
  check_latents(latents);
  at::Tensor rate = check_fs(fs, latents.size(0), "decode");
  if (latents.size(0) == 1 && !at::GradMode::is_enabled()) {
    return run_decoder(latents, *cached_decoder_inputs(n, rate));
  }
  // Step times t / fs ascend strictly, so "s_j <= s_i" is "j <= i": one mask for the batch.
  const int64_t K = config_.num_latents;
  return run_decoder(
      latents, decoder_inputs(nn::step_seconds(n, rate), rate,
                              decoder_step_mask(K, n, config_.decoder_mask, tensor_options())));
}

torch::Tensor CatModelImpl::decode_at(const torch::Tensor& latents, const torch::Tensor& timestamps,
                                      const torch::Tensor& fs) {
  check_latents(latents);
  const int64_t B = latents.size(0);
  TRAJCAT_CHECK(timestamps.defined() && timestamps.dim() == 2 && timestamps.size(0) == B &&
                    timestamps.size(1) >= 1,
                "CAT decode: timestamps must be [{}, N >= 1] (seconds), got {}", B,
                nn::shape_of(timestamps));
  TRAJCAT_CHECK(timestamps.is_floating_point(), "CAT decode: timestamps must be floating, got {}",
                c10::toString(timestamps.scalar_type()));
  at::Tensor seconds = timestamps.to(tensor_options());
  TRAJCAT_CHECK(seconds.isfinite().all().item<bool>(),
                "CAT decode: timestamps must be finite seconds");
  at::Tensor rate = check_fs(fs, B, "decode");
  return run_decoder(latents, decoder_inputs(seconds, rate,
                                             decoder_attention_mask(config_.num_latents, seconds,
                                                                    config_.decoder_mask)));
}

void CatModelImpl::check_latents(const torch::Tensor& latents) const {
  const int64_t K = config_.num_latents;
  const int64_t Dz = config_.resolved_latent_dim();
  TRAJCAT_CHECK(latents.defined() && latents.dim() == 3 && latents.size(1) == K &&
                    latents.size(2) == Dz && latents.size(0) >= 1,
                "CAT decode: latents must be [B, {}, {}], got {}", K, Dz, nn::shape_of(latents));
}

CatModelImpl::DecoderInputs CatModelImpl::decoder_inputs(const torch::Tensor& seconds,
                                                         const torch::Tensor& rate,
                                                         const torch::Tensor& mask) {
  const int64_t B = seconds.size(0);
  const int64_t N = seconds.size(1);
  DecoderInputs in;
  in.steps = N;
  in.mask = mask;
  at::Tensor queries = query_.expand({B, N, -1});
  if (config_.query_time_embedding) queries = queries + query_time_(seconds);
  if (config_.pos_encoding == PosEncoding::kLearned) {
    at::Tensor steps = (seconds * rate.unsqueeze(1)).round().to(at::kLong);
    queries = queries + learned_positions(decoder_positions_, steps);
  } else if (config_.pos_encoding == PosEncoding::kFrope) {
    in.rotary = action_rotary(config_, seconds);
  }
  if (config_.freq_conditioning) {  // every decoder token gets it: latents in run_decoder
    in.rate_embedding = decoder_freq_(rate.log()).unsqueeze(1);
    queries = queries + in.rate_embedding;
  }
  in.queries = queries;
  return in;
}

torch::Tensor CatModelImpl::run_decoder(const torch::Tensor& latents, const DecoderInputs& inputs) {
  const int64_t K = config_.num_latents;
  const int64_t B = latents.size(0);
  const int64_t N = inputs.steps;
  std::optional<nn::InferenceThreads> threads;  // small inference calls: one thread
  if (!at::GradMode::is_enabled()) threads.emplace(largest_product(config_, B, K + N));
  at::Tensor lat =
      nn::linear(from_latent_, latents.to(tensor_options())) + latent_slots_;  // [B, K, d]
  if (inputs.rate_embedding.defined()) lat = lat + inputs.rate_embedding;
  at::Tensor queries = inputs.queries.expand({B, N, -1});
  at::Tensor out = decoder_->forward_rows(at::cat({lat, queries}, 1), K, N, inputs.mask,
                                          inputs.rotary);  // the queries' outputs
  return nn::linear(action_out_, decoder_norm_(out));
}

CatOutput CatModelImpl::forward(const torch::Tensor& actions, const torch::Tensor& fs,
                                const torch::Tensor& mask, const torch::Tensor& timestamps) {
  CatOutput output;
  output.latents = encode(actions, fs, mask, timestamps);
  if (timestamps.defined()) {
    at::Tensor seconds = timestamps.to(tensor_options());
    output.reconstruction = decode_at(output.latents, seconds - seconds.narrow(1, 0, 1), fs);
  } else {
    output.reconstruction = decode(output.latents, fs, actions.size(1));
  }
  return output;
}

}  // namespace trajcat::codec
