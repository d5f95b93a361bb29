#pragma once
/// Hyperparameters of the CAT tokenizer (DESIGN.md §3): architecture, ablation switches and the
/// loss weights. Plain data with in-class defaults (the `small` preset), serialized to / from
/// JSON so it travels inside every checkpoint. No libtorch here.

#include <cstdint>
#include <string>

#include <nlohmann/json_fwd.hpp>

namespace trajcat::codec {

/// How action tokens learn where they are in time.
enum class PosEncoding {
  kFrope,    ///< F-RoPE: rotary embedding at (t / fs) · time_scale on action tokens
  kLearned,  ///< absolute embeddings indexed by the step t (no frequency information)
  kNone,     ///< no position on the action tokens or queries (ablation): the decoder's queries
             ///< keep only the query time embedding, the encoder sees an unordered set
};
/// Attention among the decoder's action queries.
enum class DecoderMask {
  kCausal,  ///< query t sees all latent tokens and queries ≤ t; latents see latents only
  kFull,    ///< every decoder token sees every decoder token
};
/// What the encoder does to each latent token after its output projection.
enum class LatentNorm {
  kRms,   ///< z_i ← z_i / rms(z_i): unit RMS per token
  kNone,  ///< left as projected
};
/// Dist(z̄_i, z̄_j) of the dispersive regularizer.
enum class DispersiveDistance {
  kCosine,  ///< 1 − cos(z̄_i, z̄_j)
  kL2,      ///< ||z̄_i − z̄_j||² / (K · D_z)
};

const char* to_string(PosEncoding value);
const char* to_string(DecoderMask value);
const char* to_string(LatentNorm value);
const char* to_string(DispersiveDistance value);
/// Parse "frope" | "learned"; throws trajcat::Error otherwise (and likewise below).
PosEncoding parse_pos_encoding(const std::string& text);
/// "causal" | "full".
DecoderMask parse_decoder_mask(const std::string& text);
/// "rms" | "none".
LatentNorm parse_latent_norm(const std::string& text);
/// "cosine" | "l2".
DispersiveDistance parse_dispersive_distance(const std::string& text);

struct CatConfig {
  int64_t action_dim = 0;      ///< D; 0 = unset (the trainer fills it from the dataset)
  int64_t num_latents = 4;     ///< K latent tokens per chunk (≥ 1)
  int64_t latent_dim = 0;      ///< D_z per latent token; 0 = same as action_dim
  int64_t d_model = 128;       ///< transformer width; divisible by heads, head dim even
  int64_t heads = 4;           ///< attention heads
  int64_t encoder_layers = 4;  ///< ≥ 1
  int64_t decoder_layers = 4;  ///< ≥ 1
  int64_t ffn_mult = 4;        ///< FFN hidden width = ffn_mult · d_model

  PosEncoding pos_encoding = PosEncoding::kFrope;
  double time_scale = 100.0;   ///< F-RoPE position = (t / fs) · time_scale (100: units of 10 ms)
  double rope_base = 10000.0;  ///< F-RoPE frequency base
  int64_t max_length = 256;    ///< learned encoding: steps t in [0, max_length)
  /// Time anchors of the latent tokens under F-RoPE. 0 (the paper): latent tokens are not
  /// rotated, they attend to every time alike. > 0: latent token k is rotated at
  /// (k + ½) / K · latent_span_s seconds, like an action at that time, so attention between
  /// latents and actions starts out local in time (set it to the window length in seconds).
  double latent_span_s = 0.0;
  DecoderMask decoder_mask = DecoderMask::kCausal;
  bool freq_conditioning = true;     ///< add an embedding of log(fs) to every token
  bool query_time_embedding = true;  ///< e_t = e + MLP(sinusoidal(t / fs)); off: e_t = e
  LatentNorm latent_norm = LatentNorm::kRms;

  DispersiveDistance dispersive_distance = DispersiveDistance::kCosine;
  double lambda = 0.1;  ///< weight of the dispersive regularizer (≥ 0)
  double eta = 1.0;     ///< its temperature (> 0)

  /// D_z: latent_dim, or action_dim when latent_dim is 0.
  int64_t resolved_latent_dim() const { return latent_dim > 0 ? latent_dim : action_dim; }

  /// Throws trajcat::Error naming the field, the expected range and the value on: K < 1,
  /// d_model < 1 or not divisible by heads, odd head dim (F-RoPE), layers < 1, ffn_mult < 1,
  /// latent_dim < 0, non-positive / non-finite time_scale, rope_base ≤ 1, max_length < 1,
  /// lambda < 0, eta ≤ 0, and latent_norm = none with dispersive l2 and lambda > 0 (the
  /// regularizer is then unbounded below: the model inflates the latents and reconstruction
  /// collapses, DESIGN.md §3). action_dim must be ≥ 1 when require_action_dim; otherwise 0
  /// ("unset") is also accepted.
  void validate(bool require_action_dim = true) const;

  /// Every field; enums as their strings, switches as booleans.
  nlohmann::json to_json() const;
  /// Starts from the defaults and overrides the fields present. Switches accept true/false or
  /// "on"/"off". Throws trajcat::Error on a non-object, an unknown key, a wrong type or a bad
  /// value (validate(false)).
  static CatConfig from_json(const nlohmann::json& json);

  /// "tiny" (d=32, 1+1 layers, 2 heads: tests), "small" (d=128, 4+4 layers, 4 heads: CPU),
  /// "paper" (d=512, 8+8 layers, 8 heads). action_dim is left unset. Throws trajcat::Error on
  /// any other name.
  static CatConfig preset(const std::string& name);
};

}  // namespace trajcat::codec
