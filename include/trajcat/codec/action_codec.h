#pragma once
/// The one interface every action representation sits behind (DESIGN.md §7): CAT and the
/// baselines (raw chunk, DCT-continuous, B-spline control points, FAST tokens, VQ codes). Users
/// compare representations on their own data through it (`trajcat bench-codecs`), and the
/// policy code picks one by name.
///
///   auto codec = make_codec("bspline", {{"control_points", 8}});
///   data::ChunkSampler chunks(train, spec, seed);
///   codec->fit(chunks, {});
///   Code code = codec->encode(chunk, 30.0);                  // chunk [N, D] in data units
///   data::Array2f back = codec->decode(code, 30.0, chunk.rows);
///   codec->save("bspline.codec");
///   auto again = load_codec("bspline.codec");                 // any codec's file
///
/// Units: chunks are in the data's own units (every codec fits and applies its own
/// normalization, stored with it). fs is the chunk's control rate in Hz; step t of a chunk is at
/// t / fs seconds. Errors: bad arguments (fs ≤ 0 or not finite, N < 1, wrong action dimension,
/// NaN input, a code of the wrong kind or shape for continuous codecs, using a codec before
/// fit()) throw trajcat::Error naming the codec and what was wrong. Discrete codecs decode any
/// token stream without throwing (see each codec).
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "trajcat/data/array.h"
#include "trajcat/data/chunk_sampler.h"

namespace trajcat {
class CheckpointReader;
class CheckpointWriter;
}  // namespace trajcat

namespace trajcat::codec {

/// What a codec turns one chunk into: continuous numbers or discrete tokens.
struct Code {
  std::vector<float> values;    ///< continuous codes, row-major with `shape`
  std::vector<int32_t> tokens;  ///< discrete codes, row-major with `shape`
  std::vector<int64_t> shape;   ///< e.g. {K, D_z} latents, {M, D} coefficients, {T} tokens
  bool discrete() const { return !tokens.empty() || values.empty(); }
  /// Numbers or tokens in this code.
  int64_t size() const { return static_cast<int64_t>(discrete() ? tokens.size() : values.size()); }
};

/// Budget for codecs that learn (CAT, VQ, FAST's BPE); ignored where not meaningful.
struct FitOptions {
  int64_t steps = 0;       ///< optimizer steps (0 = the codec's default)
  int64_t batch = 0;       ///< batch size (0 = the codec's default)
  uint64_t seed = 0;       ///< reproducible fits
  int64_t max_chunks = 0;  ///< cap on chunks enumerated by closed-form fits (0 = all windows)
  int threads = 0;         ///< 0 = all cores
  bool quiet = false;      ///< no progress line
  std::string work_dir;    ///< where a learned codec may keep checkpoints ("" = a temp dir)
};

class ActionCodec {
 public:
  virtual ~ActionCodec() = default;

  /// Registry name: "raw", "dct", "bspline", "fast", "vq", "cat".
  virtual std::string name() const = 0;
  /// The codec's settings (what make_codec() takes), e.g. {"control_points": 8}.
  virtual nlohmann::json options() const = 0;
  /// A short label for tables: "bspline M=8", "cat K=4".
  virtual std::string label() const = 0;

  /// Fits statistics / learned parts on the sampler's chunks (its dataset holds the training
  /// episodes at their rates; windows come from chunk_at() or sample()). Throws
  /// trajcat::Error when the data do not suit the codec.
  virtual void fit(data::ChunkSampler& chunks, const FitOptions& options) = 0;
  virtual bool fitted() const = 0;
  virtual int64_t action_dim() const = 0;

  /// chunk [N, D] in data units at rate fs (Hz) → code.
  virtual Code encode(const data::Array2f& chunk, double fs) const = 0;
  /// code → [n, D] actions in data units at step times t / fs, t < n.
  virtual data::Array2f decode(const Code& code, double fs, int64_t n) const = 0;

  /// Numbers (continuous) or tokens (discrete) in the code of one n-step chunk at rate fs.
  /// Variable-length codecs (FAST) return the mean over the chunks seen by fit().
  virtual double code_size(double fs, int64_t n) const = 0;
  virtual bool discrete() const = 0;
  /// Discrete codecs: the number of distinct token ids (ids are 0 .. vocabulary() − 1);
  /// continuous codecs: 0.
  virtual int64_t vocabulary() const { return 0; }
  /// Discrete codecs: whether decode(code, fs, n) reads `code` as written, without repairing
  /// it (a stream a policy predicted may be truncated, over-long or hold unknown ids; decode
  /// still returns actions for it, but they are not what any chunk encodes to). Continuous
  /// codecs: true.
  virtual bool well_formed(const Code& /*code*/, double /*fs*/, int64_t /*n*/) const {
    return true;
  }
  /// Discrete codecs: the code symbols token `id` stands for (FAST: its BPE expansion, VQ: 1;
  /// 0 for an unknown id), and the symbols of a well-formed code of an n-step chunk at fs
  /// (FAST: n · D, VQ: quantizers · tokens). What constrained decoding counts. Continuous
  /// codecs: 0.
  virtual int64_t token_symbols(int32_t /*id*/) const { return 0; }
  virtual int64_t code_symbols(double /*fs*/, int64_t /*n*/) const { return 0; }

  /// Changes the settings that act on a fitted codec without refitting it, e.g. on one loaded
  /// from a file (cat: refine_steps, refine_lr; the others have none). options() shows them
  /// afterwards. Throws trajcat::Error naming the codec and a key it does not take this way, or
  /// an invalid value (the codec is then unchanged).
  virtual void set_inference_options(const nlohmann::json& options);

  /// Writes the codec (name, options, fitted state) atomically as a checksummed checkpoint.
  void save(const std::string& path) const;

 protected:
  /// Adds the fitted state to `writer` (save() adds the name and options).
  virtual void save_state(CheckpointWriter& writer) const = 0;
};

/// Creates an unfitted codec by registry name with its options (unknown options are errors).
/// Throws trajcat::Error listing the valid names for an unknown one.
std::unique_ptr<ActionCodec> make_codec(const std::string& name,
                                        const nlohmann::json& options = nlohmann::json::object());
/// Loads any codec written by ActionCodec::save() (and a CAT tokenizer checkpoint, as "cat").
/// The checkpoint is verified first; throws trajcat::Error naming the file on any problem.
std::unique_ptr<ActionCodec> load_codec(const std::string& path);
/// The same from an already verified checkpoint (e.g. a codec embedded in a policy file).
std::unique_ptr<ActionCodec> load_codec(const CheckpointReader& reader);
/// Every registered name, in presentation order.
std::vector<std::string> codec_names();

}  // namespace trajcat::codec
