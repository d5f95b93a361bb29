#include "token_representation.h"

#include <algorithm>
#include <limits>

#include <ATen/ATen.h>
#include <fmt/ranges.h>

#include "trajcat/codec/action_codec.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/checkpoint_file.h"

namespace trajcat::policy {
namespace {

using nlohmann::json;

/// Token streams of a discrete codec as [L, 1] id targets: the stream, the stop token
/// (id = vocabulary), stop tokens to the end.
class TokenRepresentation : public TargetRepresentation {
 public:
  TokenRepresentation(std::string bytes, std::unique_ptr<codec::ActionCodec> codec,
                      int64_t max_tokens)
      : bytes_(std::move(bytes)), codec_(std::move(codec)), max_tokens_(max_tokens) {
    for (int32_t id = 0; id < codec_->vocabulary(); ++id) {
      symbols_.push_back(codec_->token_symbols(id));
      longest_ = std::max(longest_, symbols_.back());
    }
  }

  std::string name() const override { return codec_->name(); }
  int64_t tokens(double, double) const override { return max_tokens_ + 1; }
  int64_t token_dim() const override { return 1; }
  int64_t vocabulary() const override { return codec_->vocabulary(); }

  /// The ids of one chunk's code.
  std::vector<int32_t> stream(const data::Array2f& chunk, double fs) const {
    return codec_->encode(chunk, fs).tokens;
  }

  /// [B, L, 1] targets of streams (each at most max_tokens long).
  at::Tensor pack(const std::vector<std::vector<int32_t>>& streams) const {
    const int64_t L = max_tokens_ + 1;
    at::Tensor out = at::full({static_cast<int64_t>(streams.size()), L, 1},
                              static_cast<float>(vocabulary()), at::kFloat);
    for (size_t b = 0; b < streams.size(); ++b) {
      TRAJCAT_CHECK(static_cast<int64_t>(streams[b].size()) <= max_tokens_,
                    "{} policy: a chunk encodes to {} tokens, the policy predicts at most {}",
                    name(), streams[b].size(), max_tokens_);
      float* row = out[static_cast<int64_t>(b)].data_ptr<float>();
      for (size_t i = 0; i < streams[b].size(); ++i) row[i] = static_cast<float>(streams[b][i]);
    }
    return out;
  }

  Targets encode(const data::ChunkBatch& batch) const override {
    std::vector<std::vector<int32_t>> streams;
    for (int64_t b = 0; b < batch.batch; ++b) {
      data::Array2f chunk(batch.steps, batch.dim);
      const float* src = batch.actions.data() + b * batch.steps * batch.dim;
      std::copy(src, src + batch.steps * batch.dim, chunk.values.begin());
      streams.push_back(stream(chunk, batch.fs[static_cast<size_t>(b)]));
    }
    Targets t;
    t.values = pack(streams);
    t.mask = at::ones({batch.batch, max_tokens_ + 1}, at::kFloat);  // the loss masks past stop
    return t;
  }

  data::Array2f decode(const at::Tensor& targets, double fs, int64_t n) const override {
    TRAJCAT_CHECK(targets.dim() == 2 && targets.size(1) == 1,
                  "{} decode: targets {} are not [L, 1] token ids", name(), targets.sizes().vec());
    const at::Tensor ids = targets.to(at::kFloat).contiguous();
    const float* v = ids.data_ptr<float>();
    codec::Code code;
    bool stopped = false;
    for (int64_t i = 0; i < ids.size(0); ++i) {
      if (v[i] == static_cast<float>(vocabulary())) {
        stopped = true;
        break;
      }
      code.tokens.push_back(static_cast<int32_t>(v[i]));
    }
    code.shape = {static_cast<int64_t>(code.tokens.size())};
    if (!stopped) {
      throw UndecodableTokens(
          fmt::format("{} decode: no stop token in {} predicted tokens", name(), ids.size(0)));
    }
    if (code.tokens.empty() || !codec_->well_formed(code, fs, n)) {
      throw UndecodableTokens(
          fmt::format("{} decode: the {} predicted tokens are no {}-step chunk's code", name(),
                      code.tokens.size(), n));
    }
    return codec_->decode(code, fs, n);
  }

  void mask_next_token(const std::vector<int64_t>& stream, double fs, int64_t n,
                       at::Tensor& logits) const override {
    const int64_t V = vocabulary();
    int64_t done = 0;
    for (int64_t id : stream) done += id >= 0 && id < V ? symbols_[static_cast<size_t>(id)] : 0;
    const int64_t target = codec_->code_symbols(fs, n);
    // Codec tokens that may still follow the next one (the stop token needs no position of
    // the stream's max_tokens).
    const int64_t left = max_tokens_ - static_cast<int64_t>(stream.size()) - 1;
    at::Tensor allowed = at::zeros({V + 1}, at::kBool);
    bool* a = allowed.data_ptr<bool>();
    for (int64_t id = 0; left >= 0 && id < V; ++id) {
      const int64_t k = symbols_[static_cast<size_t>(id)];
      a[id] = k > 0 && done + k <= target && target - done - k <= left * longest_;
    }
    a[V] = done == target;
    if (!allowed.any().item<bool>()) return;
    logits.masked_fill_(allowed.logical_not(), -std::numeric_limits<float>::infinity());
  }

  void save(CheckpointWriter& writer) const override {
    writer.put_json("representation", {{"name", codec_->name()},
                                       {"codec", codec_->name()},
                                       {"label", codec_->label()},
                                       {"max_tokens", max_tokens_}});
    writer.put_blob("codec", bytes_);
  }

 private:
  std::string bytes_;
  std::unique_ptr<codec::ActionCodec> codec_;
  int64_t max_tokens_;
  std::vector<int64_t> symbols_;  ///< code symbols per token id
  int64_t longest_ = 0;           ///< the most symbols one token stands for
};

std::unique_ptr<codec::ActionCodec> checked_codec(std::unique_ptr<codec::ActionCodec> codec,
                                                  const std::string& name,
                                                  const std::string& where) {
  TRAJCAT_CHECK(codec->discrete(),
                "'{}' is the continuous codec '{}': --repr {} needs a fitted {} codec (continuous "
                "codes are --repr codec)",
                where, codec->label(), name, name);
  TRAJCAT_CHECK(codec->name() == name, "'{}' is a {} codec, not {}", where, codec->name(), name);
  TRAJCAT_CHECK(codec->vocabulary() >= 1, "'{}': the {} codec has no token vocabulary", where,
                name);
  return codec;
}

}  // namespace

std::unique_ptr<TargetRepresentation> make_token_representation(const std::string& name,
                                                                const std::string& codec_path,
                                                                const data::ChunkSampler& windows,
                                                                at::Tensor* window_targets) {
  std::string bytes = read_file(codec_path);
  std::unique_ptr<codec::ActionCodec> codec =
      checked_codec(codec::load_codec(codec_path), name, codec_path);
  const int64_t D = windows.dataset().action_dim();
  TRAJCAT_CHECK(codec->action_dim() == D,
                "codec '{}' encodes {}-dimensional actions; the data has {}", codec_path,
                codec->action_dim(), D);
  std::vector<std::vector<int32_t>> streams;
  size_t longest = 1;
  for (int64_t i = 0; i < windows.size(); ++i) {
    const data::Chunk c = windows.chunk_at(i);
    streams.push_back(codec->encode(c.actions, c.fs).tokens);
    longest = std::max(longest, streams.back().size());
  }
  auto r = std::make_unique<TokenRepresentation>(std::move(bytes), std::move(codec),
                                                 static_cast<int64_t>(longest));
  if (window_targets != nullptr) *window_targets = r->pack(streams);
  return r;
}

std::unique_ptr<TargetRepresentation> load_token_representation(const CheckpointReader& reader) {
  const json& r = reader.json("representation");
  const std::string name = r.value("name", "");
  std::unique_ptr<codec::ActionCodec> codec =
      checked_codec(codec::load_codec(CheckpointReader::from_bytes(
                        reader.blob("codec"), reader.path() + " (embedded codec)")),
                    name, reader.path());
  const int64_t max_tokens = r.value("max_tokens", int64_t{0});
  TRAJCAT_CHECK(max_tokens >= 1 && max_tokens < (int64_t{1} << 20),
                "policy checkpoint '{}': bad max_tokens {}", reader.path(), max_tokens);
  return std::make_unique<TokenRepresentation>(reader.blob("codec"), std::move(codec), max_tokens);
}

}  // namespace trajcat::policy
