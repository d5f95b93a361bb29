#pragma once
/// "fast": FAST action tokens (Pertsch et al. 2025; DESIGN.md §7), following the public
/// reference processor (physical-intelligence/fast, processing_action_tokenizer.py) with the
/// differences listed in docs/codecs.md.
///
/// encode(chunk [N, D], fs): normalize with the per-dimension quantile normalizer fitted in fit()
/// (values in [−1, 1]), orthonormal DCT-II over time per dimension, multiply by "scale" and round
/// half to even, flatten low frequencies first (coefficient 0 of every dimension, then
/// coefficient 1, ...), shift by the training minimum ("min token") so the integers start at 0
/// (clamped to the trained range), and BPE-encode the N·D symbols (bpe.h). Code: discrete, shape
/// {T}, T varies with the chunk (smooth chunks give fewer tokens).
///
/// fit(): the normalizer on every frame of the training episodes, then the BPE on the integer
/// streams of at most FitOptions::max_chunks windows (0: kDefaultMaxChunks), drawn without
/// replacement reproducibly from FitOptions::seed when there are more windows. Throws
/// trajcat::Error when the integer range exceeds vocab_size (raise vocab_size or lower scale).
///
/// decode(code, fs, n) never throws on the token stream (only on fs, n or an unfitted codec):
/// unknown ids are skipped; the expanded symbols are read as an N'-step chunk, N' = symbols / D,
/// when the stream is well formed (no unknown ids, a whole number of steps, N' = n or a length
/// seen in fit()), and resampled to n steps by evaluating the cosine series at (t + ½) / n;
/// otherwise (truncated, padded, over-long or random streams) the coefficients are zero-padded
/// or cut to n·D and inverted as an n-step chunk. The result is [n, D] in data units.
/// code_size(fs, n): mean tokens per chunk measured in fit() for chunks of n steps; for an n
/// never seen, the mean of the nearest fitted length N scaled by n / N.
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trajcat/codec/action_codec.h"
#include "trajcat/codec/bpe.h"
#include "trajcat/data/normalizer.h"

namespace trajcat::codec {

class FastCodec final : public ActionCodec {
 public:
  /// Windows the BPE is trained on when FitOptions::max_chunks is 0.
  static constexpr int64_t kDefaultMaxChunks = 20000;

  /// Options: {"scale": s (0 < s ≤ 1e4, default 10), "vocab_size": V (2 ≤ V ≤ 2^20, default
  /// 1024)}; unknown keys throw.
  explicit FastCodec(const nlohmann::json& options = nlohmann::json::object());
  /// Restores a codec written by save(); throws trajcat::Error on a bad section.
  static std::unique_ptr<FastCodec> from_checkpoint(const CheckpointReader& reader);

  std::string name() const override { return "fast"; }
  nlohmann::json options() const override;
  std::string label() const override;

  void fit(data::ChunkSampler& chunks, const FitOptions& options) override;
  bool fitted() const override { return normalizer_.dim() > 0; }
  int64_t action_dim() const override { return normalizer_.dim(); }

  Code encode(const data::Array2f& chunk, double fs) const override;
  data::Array2f decode(const Code& code, double fs, int64_t n) const override;
  double code_size(double fs, int64_t n) const override;
  bool discrete() const override { return true; }
  /// The BPE's vocabulary (after fit()).
  int64_t vocabulary() const override { return bpe_.vocab_size(); }
  /// No unknown id, expands to a whole number of steps N' that is n or a length seen in fit().
  bool well_formed(const Code& code, double fs, int64_t n) const override;
  int64_t token_symbols(int32_t id) const override { return bpe_.token_length(id); }
  int64_t code_symbols(double, int64_t n) const override { return n * action_dim(); }

  double scale() const { return scale_; }
  int64_t min_token() const { return min_token_; }
  const Bpe& bpe() const { return bpe_; }
  /// N → mean tokens per N-step chunk over the windows fit() saw.
  const std::map<int64_t, double>& mean_tokens() const { return mean_tokens_; }
  const data::Normalizer& normalizer() const { return normalizer_; }

 protected:
  void save_state(CheckpointWriter& writer) const override;

 private:
  double scale_ = 10.0;
  int64_t vocab_size_ = 1024;
  int64_t min_token_ = 0;
  Bpe bpe_;
  std::map<int64_t, double> mean_tokens_;
  data::Normalizer normalizer_;

  /// The symbols of `code` and the step count they are read as (see the file comment).
  std::vector<int32_t> symbols_of(const Code& code, int64_t n, int64_t& source,
                                  bool& as_written) const;
};

}  // namespace trajcat::codec
