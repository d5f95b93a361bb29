#pragma once
/// What a flow-matching policy predicts, and how that becomes actions (DESIGN.md §5). The
/// representation is the only thing that differs between the policies of an experiment.
///
/// - "raw": the chunk normalized per dimension (quantile, statistics fitted on the training
///   actions): L = N tokens of D numbers; padded steps past an episode end carry no loss.
/// - "cat": the K×D_z latents of a frozen CAT tokenizer, standardized per (token, dimension)
///   with the mean/std of the training windows' latents; decoded by the tokenizer at the control
///   rate. The tokenizer checkpoint travels inside the policy checkpoint.
/// - "codec": the code of any fitted continuous ActionCodec (codec/action_codec.h: dct,
///   bspline, raw, ...), an R×C array per chunk, standardized per value like "cat"; the codec
///   file travels inside the policy checkpoint.
/// - "fast" / "vq": the token stream of a fitted discrete codec, for the autoregressive head
///   (policy_model.h): L = the longest training stream + 1 positions of one id each (the
///   stream, then the stop token, then stop tokens as padding), not standardized. decode()
///   reads the ids up to the first stop token and throws UndecodableTokens when there is none
///   or the codec would have to repair the stream (ActionCodec::well_formed).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <ATen/core/Tensor.h>
#include <nlohmann/json.hpp>

#include "trajcat/core/error.h"
#include "trajcat/data/array.h"
#include "trajcat/data/chunk_sampler.h"
#include "trajcat/data/normalizer.h"

namespace trajcat {
class CheckpointReader;
class CheckpointWriter;
}  // namespace trajcat
namespace trajcat::codec {
class CatTokenizer;
}

namespace trajcat::policy {

/// A predicted token stream that is no chunk's code (no stop token, unknown ids, a length the
/// codec does not read as written): the caller decides what to execute instead (RecedingHorizon
/// holds the last action).
class UndecodableTokens : public Error {
 public:
  using Error::Error;
};

struct Targets {
  at::Tensor values;  ///< [B, L, D_t] float32
  at::Tensor mask;    ///< [B, L] float32: 1 = carries loss
};

class TargetRepresentation {
 public:
  virtual ~TargetRepresentation() = default;
  virtual std::string name() const = 0;
  /// L at control rate fs with window window_s.
  virtual int64_t tokens(double fs, double window_s) const = 0;
  virtual int64_t token_dim() const = 0;
  /// fast / vq: the codec's token ids (0 .. vocabulary() − 1); 0 for continuous targets.
  virtual int64_t vocabulary() const { return 0; }
  /// fast / vq constrained decoding: sets to −inf the logits [vocabulary() + 1] of every next
  /// token that cannot lead to a well-formed code of an n-step chunk at fs after `stream` (a
  /// codec token that would overshoot its symbols, the stop token before they are complete).
  /// Leaves the logits as they are when nothing would remain. No-op for continuous targets.
  virtual void mask_next_token(const std::vector<int64_t>& /*stream*/, double /*fs*/, int64_t /*n*/,
                               at::Tensor& /*logits*/) const {}
  /// Training targets of a batch of chunks (actions in data units).
  virtual Targets encode(const data::ChunkBatch& batch) const = 0;
  /// targets [L, D_t] → actions [n, D] in data units at rate fs.
  virtual data::Array2f decode(const at::Tensor& targets, double fs, int64_t n) const = 0;
  /// targets [L, D_t] → actions [len(times), D] at `times` seconds from the chunk start
  /// (finite, ≥ 0), conditioned on rate fs, for a window of n steps at fs. CAT decodes at the
  /// times themselves; the others decode the n steps and interpolate linearly between them
  /// (the last step is held past the window). Throws trajcat::Error for a non-finite or
  /// negative time.
  virtual data::Array2f decode_at(const at::Tensor& targets, double fs, int64_t n,
                                  const std::vector<double>& times) const;
  /// Writes the representation's sections ("representation" JSON and blobs).
  virtual void save(CheckpointWriter& writer) const = 0;
};

/// Raw chunks with a quantile normalizer fitted on `train`'s actions.
std::unique_ptr<TargetRepresentation> make_raw_representation(const data::Dataset& train);

/// CAT latents: loads the tokenizer at `tokenizer_path` (verified) and measures the latent
/// statistics on every window of `windows` (encoded in batches of `batch`). With
/// `window_targets`, also returns every window's standardized latents [W, K, D_z] in window
/// order, so training need not encode again. Throws trajcat::Error when the tokenizer's action
/// dimension differs from the data's.
std::unique_ptr<TargetRepresentation> make_cat_representation(const std::string& tokenizer_path,
                                                              const data::ChunkSampler& windows,
                                                              int64_t batch = 256,
                                                              at::Tensor* window_targets = nullptr);

/// A fitted continuous codec (a file written by ActionCodec::save, e.g. by bench-codecs),
/// with per-value statistics of the codes of every window of `windows`. Throws trajcat::Error
/// for a discrete codec or another action dimension.
std::unique_ptr<TargetRepresentation> make_codec_representation(
    const std::string& codec_path, const data::ChunkSampler& windows,
    at::Tensor* window_targets = nullptr);

/// A fitted discrete codec's token streams for an autoregressive policy: `name` ("fast" or
/// "vq") must be the codec's. Encodes every window of `windows`; the longest stream sets the
/// positions. With `window_targets`, also returns every window's targets [W, L, 1] (ids as
/// floats) in window order. Throws trajcat::Error for a continuous codec, another codec than
/// `name` or another action dimension.
std::unique_ptr<TargetRepresentation> make_token_representation(
    const std::string& name, const std::string& codec_path, const data::ChunkSampler& windows,
    at::Tensor* window_targets = nullptr);

/// Reads the representation saved in a policy checkpoint.
std::unique_ptr<TargetRepresentation> load_representation(const CheckpointReader& reader);

}  // namespace trajcat::policy
