#include "trajcat/codec/fast_codec.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <unordered_set>

#include "codec/baseline_support.h"
#include "codec/codec_factories.h"
#include "codec/cosine_series.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"

namespace trajcat::codec {
namespace {
const std::string kName = "fast";

/// Uniform integer in [0, n) from a 64-bit generator, the same on every platform.
uint64_t uniform_below(std::mt19937_64& rng, uint64_t n) {
  const uint64_t limit =
      std::numeric_limits<uint64_t>::max() - std::numeric_limits<uint64_t>::max() % n;
  uint64_t x = rng();
  while (x >= limit) x = rng();
  return x % n;
}

/// `count` distinct indices in [0, total), sorted (Floyd's algorithm); all of them when
/// count ≥ total.
std::vector<int64_t> pick_windows(int64_t total, int64_t count, uint64_t seed) {
  std::vector<int64_t> out;
  if (count >= total) {
    out.resize(static_cast<size_t>(total));
    for (int64_t i = 0; i < total; ++i) out[static_cast<size_t>(i)] = i;
    return out;
  }
  std::mt19937_64 rng(seed);
  std::unordered_set<int64_t> chosen;
  chosen.reserve(static_cast<size_t>(count) * 2);
  for (int64_t j = total - count; j < total; ++j) {
    const int64_t t = static_cast<int64_t>(uniform_below(rng, static_cast<uint64_t>(j + 1)));
    if (!chosen.insert(t).second) chosen.insert(j);
  }
  out.assign(chosen.begin(), chosen.end());
  std::sort(out.begin(), out.end());
  return out;
}

struct FastOptions {
  double scale = 10.0;  ///< DCT coefficients are multiplied by this, then rounded; [1e-6, 1e4]
  int64_t vocab_size = 1024;  ///< BPE vocabulary; [2, 2^20]
};

template <class Self, class Fields>
fields::For<Self, FastOptions> visit_fields(Self& o, Fields& f) {
  f("scale", o.scale);
  f("vocab_size", o.vocab_size);
}

}  // namespace

FastCodec::FastCodec(const nlohmann::json& options) {
  const auto o = detail::parse_options<FastOptions>(kName, options);
  detail::check_option_range(kName, "scale", o.scale, 1e-6, 1e4);
  detail::check_option_range(kName, "vocab_size", static_cast<double>(o.vocab_size), 2,
                             static_cast<double>(int64_t{1} << 20));
  scale_ = o.scale;
  vocab_size_ = o.vocab_size;
}

nlohmann::json FastCodec::options() const {
  return fields::to_json(FastOptions{scale_, vocab_size_});
}

std::string FastCodec::label() const {
  return fmt::format("fast s={:g} V={}", scale_, vocab_size_);
}

void FastCodec::fit(data::ChunkSampler& chunks, const FitOptions& options) {
  data::Normalizer normalizer = detail::fit_normalizer(kName, chunks);
  const int64_t D = normalizer.dim();
  const int64_t cap = options.max_chunks > 0 ? options.max_chunks : kDefaultMaxChunks;
  const std::vector<int64_t> windows = pick_windows(chunks.size(), cap, options.seed);

  std::vector<std::vector<int64_t>> rounded(windows.size());
  std::vector<int64_t> steps(windows.size());
  int64_t low = std::numeric_limits<int64_t>::max(), high = std::numeric_limits<int64_t>::min();
  for (size_t w = 0; w < windows.size(); ++w) {
    data::Array2f x = chunks.chunk_at(windows[w]).actions;
    normalizer.normalize(x);
    const std::vector<double> c = detail::dct2_ortho(x.values.data(), x.rows, D, x.rows);
    std::vector<int64_t>& q = rounded[w];
    q.resize(c.size());
    for (size_t i = 0; i < c.size(); ++i) {
      q[i] = static_cast<int64_t>(std::nearbyint(c[i] * scale_));
      low = std::min(low, q[i]);
      high = std::max(high, q[i]);
    }
    steps[w] = x.rows;
  }
  TRAJCAT_CHECK(!windows.empty(), "fast codec: no training windows");
  const int64_t alphabet = high - low + 1;
  TRAJCAT_CHECK(alphabet <= vocab_size_,
                "fast codec: the rounded DCT coefficients span {} values ({}..{}) at scale {:g}, "
                "more than vocab_size {}; raise vocab_size or lower scale",
                alphabet, low, high, scale_, vocab_size_);
  std::vector<std::vector<int32_t>> symbols(windows.size());
  for (size_t w = 0; w < windows.size(); ++w) {
    symbols[w].resize(rounded[w].size());
    for (size_t i = 0; i < rounded[w].size(); ++i) {
      symbols[w][i] = static_cast<int32_t>(rounded[w][i] - low);
    }
    std::vector<int64_t>().swap(rounded[w]);
  }
  std::vector<int64_t> lengths;
  Bpe bpe = Bpe::train(symbols, static_cast<int32_t>(alphabet), static_cast<int32_t>(vocab_size_),
                       2, &lengths);

  std::map<int64_t, std::pair<double, int64_t>> sums;
  for (size_t w = 0; w < windows.size(); ++w) {
    auto& s = sums[steps[w]];
    s.first += static_cast<double>(lengths[w]);
    s.second += 1;
  }
  mean_tokens_.clear();
  for (const auto& [n, s] : sums) mean_tokens_[n] = s.first / static_cast<double>(s.second);
  min_token_ = low;
  bpe_ = std::move(bpe);
  normalizer_ = std::move(normalizer);
}

Code FastCodec::encode(const data::Array2f& chunk, double fs) const {
  detail::check_fitted(kName, fitted(), "encode");
  detail::check_rate(kName, fs);
  detail::check_chunk(kName, chunk, action_dim());
  data::Array2f x = chunk;
  normalizer_.normalize(x);
  const std::vector<double> c = detail::dct2_ortho(x.values.data(), x.rows, x.cols, x.rows);
  const int64_t top = bpe_.alphabet_size() - 1;
  std::vector<int32_t> symbols(c.size());
  for (size_t i = 0; i < c.size(); ++i) {
    const double q = std::nearbyint(c[i] * scale_) - static_cast<double>(min_token_);
    symbols[i] = static_cast<int32_t>(std::clamp(q, 0.0, static_cast<double>(top)));
  }
  Code code;
  code.tokens = bpe_.encode(symbols);
  code.shape = {static_cast<int64_t>(code.tokens.size())};
  return code;
}

std::vector<int32_t> FastCodec::symbols_of(const Code& code, int64_t n, int64_t& source,
                                           bool& as_written) const {
  const int64_t D = action_dim();
  const int64_t longest = mean_tokens_.empty() ? n : std::max(n, mean_tokens_.rbegin()->first);
  int64_t unknown = 0;
  bool truncated = false;
  std::vector<int32_t> symbols = bpe_.decode(code.tokens, longest * D + 1, &unknown, &truncated);
  const int64_t k = static_cast<int64_t>(symbols.size());
  as_written = unknown == 0 && !truncated && k > 0 && k % D == 0 && k / D <= longest &&
               (k / D == n || mean_tokens_.count(k / D) > 0);
  source = as_written ? k / D : n;
  return symbols;
}

bool FastCodec::well_formed(const Code& code, double fs, int64_t n) const {
  detail::check_fitted(kName, fitted(), "well_formed");
  detail::check_rate(kName, fs);
  detail::check_steps(kName, n);
  int64_t source = 0;
  bool as_written = false;
  symbols_of(code, n, source, as_written);
  return as_written;
}

data::Array2f FastCodec::decode(const Code& code, double fs, int64_t n) const {
  detail::check_fitted(kName, fitted(), "decode");
  detail::check_rate(kName, fs);
  detail::check_steps(kName, n);
  const int64_t D = action_dim();
  int64_t source = n;
  bool as_written = false;
  const std::vector<int32_t> symbols = symbols_of(code, n, source, as_written);
  std::vector<double> coeffs(static_cast<size_t>(source * D), 0.0);
  const size_t used = std::min(coeffs.size(), symbols.size());
  for (size_t i = 0; i < used; ++i) {
    coeffs[i] = (static_cast<double>(symbols[i]) + static_cast<double>(min_token_)) / scale_;
  }
  data::Array2f out(n, D);
  detail::eval_dct_series(coeffs.data(), source, source, D, n, out.values.data());
  normalizer_.denormalize(out);
  return out;
}

double FastCodec::code_size(double fs, int64_t n) const {
  detail::check_fitted(kName, fitted(), "code_size");
  detail::check_rate(kName, fs);
  detail::check_steps(kName, n);
  auto exact = mean_tokens_.find(n);
  if (exact != mean_tokens_.end()) return exact->second;
  int64_t best = mean_tokens_.begin()->first;
  for (const auto& [steps, mean] : mean_tokens_) {
    if (std::llabs(steps - n) <= std::llabs(best - n)) best = steps;
  }
  return mean_tokens_.at(best) * static_cast<double>(n) / static_cast<double>(best);
}

void FastCodec::save_state(CheckpointWriter& writer) const {
  detail::put_normalizer(writer, normalizer_);
  nlohmann::json sizes = nlohmann::json::array();
  for (const auto& [n, mean] : mean_tokens_) sizes.push_back({n, mean});
  writer.put_json(
      "fast",
      {{"min_token", min_token_}, {"bpe", bpe_.to_json()}, {"mean_tokens", std::move(sizes)}});
}

std::unique_ptr<FastCodec> FastCodec::from_checkpoint(const CheckpointReader& reader) {
  auto codec = std::make_unique<FastCodec>(detail::read_options(reader));
  data::Normalizer normalizer = detail::read_normalizer(kName, reader);
  const nlohmann::json& state = reader.json("fast");
  try {
    TRAJCAT_CHECK(state.is_object(), "expected a JSON object");
    TRAJCAT_CHECK(state.contains("min_token") && state.at("min_token").is_number_integer(),
                  "'min_token' must be an integer");
    codec->min_token_ = state.at("min_token").get<int64_t>();
    TRAJCAT_CHECK(std::llabs(codec->min_token_) < (int64_t{1} << 40),
                  "'min_token' is out of range");
    TRAJCAT_CHECK(state.contains("bpe"), "'bpe' is missing");
    codec->bpe_ = Bpe::from_json(state.at("bpe"));
    TRAJCAT_CHECK(codec->bpe_.vocab_size() <= codec->vocab_size_,
                  "the BPE has {} tokens, more than vocab_size {}", codec->bpe_.vocab_size(),
                  codec->vocab_size_);
    TRAJCAT_CHECK(state.contains("mean_tokens") && state.at("mean_tokens").is_array() &&
                      !state.at("mean_tokens").empty(),
                  "'mean_tokens' must be a non-empty array");
    for (const auto& item : state.at("mean_tokens")) {
      TRAJCAT_CHECK(
          item.is_array() && item.size() == 2 && item[0].is_number_integer() && item[1].is_number(),
          "'mean_tokens' entries must be [steps, mean]");
      const int64_t n = item[0].get<int64_t>();
      const double mean = item[1].get<double>();
      TRAJCAT_CHECK(n >= 1 && n <= detail::kMaxDecodeSteps && std::isfinite(mean) && mean >= 0,
                    "'mean_tokens' entry [{}, {}] is out of range", n, mean);
      codec->mean_tokens_[n] = mean;
    }
  } catch (const Error& e) {
    fail("fast codec: bad 'fast' section: {}", e.what());
  }
  codec->normalizer_ = std::move(normalizer);
  return codec;
}

std::unique_ptr<ActionCodec> make_fast_codec(const nlohmann::json& options) {
  return std::make_unique<FastCodec>(options);
}

std::unique_ptr<ActionCodec> load_fast_codec(const CheckpointReader& reader) {
  return FastCodec::from_checkpoint(reader);
}

}  // namespace trajcat::codec
