#include "trajcat/codec/raw_codec.h"

#include <algorithm>
#include <cmath>

#include "codec/baseline_support.h"
#include "codec/codec_factories.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"

namespace trajcat::codec {
namespace {
const std::string kName = "raw";

struct RawOptions {};  // raw chunks take no options

template <class Self, class Fields>
fields::For<Self, RawOptions> visit_fields(Self&, Fields&) {}

}  // namespace

RawCodec::RawCodec(const nlohmann::json& options) {
  detail::parse_options<RawOptions>(kName, options);  // rejects any key
}

std::unique_ptr<RawCodec> RawCodec::from_checkpoint(const CheckpointReader& reader) {
  auto codec = std::make_unique<RawCodec>(detail::read_options(reader));
  codec->normalizer_ = detail::read_normalizer(kName, reader);
  return codec;
}

void RawCodec::fit(data::ChunkSampler& chunks, const FitOptions& /*options*/) {
  normalizer_ = detail::fit_normalizer(kName, chunks);
}

Code RawCodec::encode(const data::Array2f& chunk, double fs) const {
  detail::check_fitted(kName, fitted(), "encode");
  detail::check_rate(kName, fs);
  detail::check_chunk(kName, chunk, action_dim());
  data::Array2f normalized = chunk;
  normalizer_.normalize(normalized);
  Code code;
  code.values = std::move(normalized.values);
  code.shape = {chunk.rows, chunk.cols};
  return code;
}

data::Array2f RawCodec::decode(const Code& code, double fs, int64_t n) const {
  detail::check_fitted(kName, fitted(), "decode");
  detail::check_rate(kName, fs);
  detail::check_steps(kName, n);
  const int64_t D = action_dim();
  const int64_t N = detail::check_continuous_code(kName, code, -1, D);
  data::Array2f out(n, D);
  if (n == N) {
    out.values = code.values;
  } else {
    for (int64_t t = 0; t < n; ++t) {
      const double s =
          std::min(static_cast<double>(t) * static_cast<double>(N) / static_cast<double>(n),
                   static_cast<double>(N - 1));
      const int64_t s0 = static_cast<int64_t>(std::floor(s));
      const int64_t s1 = std::min(s0 + 1, N - 1);
      const double w = s - static_cast<double>(s0);
      for (int64_t d = 0; d < D; ++d) {
        const double a = code.values[static_cast<size_t>(s0 * D + d)];
        const double b = code.values[static_cast<size_t>(s1 * D + d)];
        out.at(t, d) = static_cast<float>(a + w * (b - a));
      }
    }
  }
  normalizer_.denormalize(out);
  return out;
}

double RawCodec::code_size(double fs, int64_t n) const {
  detail::check_fitted(kName, fitted(), "code_size");
  detail::check_rate(kName, fs);
  detail::check_steps(kName, n);
  return static_cast<double>(n * action_dim());
}

void RawCodec::save_state(CheckpointWriter& writer) const {
  detail::put_normalizer(writer, normalizer_);
}

std::unique_ptr<ActionCodec> make_raw_codec(const nlohmann::json& options) {
  return std::make_unique<RawCodec>(options);
}

std::unique_ptr<ActionCodec> load_raw_codec(const CheckpointReader& reader) {
  return RawCodec::from_checkpoint(reader);
}

}  // namespace trajcat::codec
