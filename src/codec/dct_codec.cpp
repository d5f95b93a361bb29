#include "trajcat/codec/dct_codec.h"

#include <cmath>

#include "codec/baseline_support.h"
#include "codec/codec_factories.h"
#include "codec/cosine_series.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/error.h"

namespace trajcat::codec {
namespace {
const std::string kName = "dct";

struct DctOptions {
  int64_t coefficients = 8;  ///< M per dimension, [1, 4096]
};

template <class Self, class Fields>
fields::For<Self, DctOptions> visit_fields(Self& o, Fields& f) {
  f("coefficients", o.coefficients);
}

}  // namespace

DctCodec::DctCodec(const nlohmann::json& options) {
  const auto o = detail::parse_options<DctOptions>(kName, options);
  detail::check_option_range(kName, "coefficients", static_cast<double>(o.coefficients), 1, 4096);
  coefficients_ = o.coefficients;
}

std::unique_ptr<DctCodec> DctCodec::from_checkpoint(const CheckpointReader& reader) {
  auto codec = std::make_unique<DctCodec>(detail::read_options(reader));
  codec->normalizer_ = detail::read_normalizer(kName, reader);
  return codec;
}

nlohmann::json DctCodec::options() const { return fields::to_json(DctOptions{coefficients_}); }

std::string DctCodec::label() const { return "dct M=" + std::to_string(coefficients_); }

void DctCodec::fit(data::ChunkSampler& chunks, const FitOptions& /*options*/) {
  normalizer_ = detail::fit_normalizer(kName, chunks);
}

Code DctCodec::encode(const data::Array2f& chunk, double fs) const {
  detail::check_fitted(kName, fitted(), "encode");
  detail::check_rate(kName, fs);
  detail::check_chunk(kName, chunk, action_dim());
  data::Array2f x = chunk;
  normalizer_.normalize(x);
  std::vector<double> c = detail::dct2_ortho(x.values.data(), x.rows, x.cols, coefficients_);
  const double inv_sqrt_n = 1.0 / std::sqrt(static_cast<double>(chunk.rows));
  Code code;
  code.values.resize(c.size());
  for (size_t i = 0; i < c.size(); ++i) code.values[i] = static_cast<float>(c[i] * inv_sqrt_n);
  code.shape = {coefficients_, chunk.cols};
  return code;
}

data::Array2f DctCodec::decode(const Code& code, double fs, int64_t n) const {
  detail::check_fitted(kName, fitted(), "decode");
  detail::check_rate(kName, fs);
  detail::check_steps(kName, n);
  const int64_t D = action_dim();
  detail::check_continuous_code(kName, code, coefficients_, D);
  std::vector<double> z(code.values.begin(), code.values.end());
  data::Array2f out(n, D);
  // z_k = c_k / √N: the series normalization a_k(N)·c_k = z_k·a_k(1), so evaluate with N = 1.
  detail::eval_dct_series(z.data(), coefficients_, 1, D, n, out.values.data());
  normalizer_.denormalize(out);
  return out;
}

double DctCodec::code_size(double fs, int64_t n) const {
  detail::check_fitted(kName, fitted(), "code_size");
  detail::check_rate(kName, fs);
  detail::check_steps(kName, n);
  return static_cast<double>(coefficients_ * action_dim());
}

void DctCodec::save_state(CheckpointWriter& writer) const {
  detail::put_normalizer(writer, normalizer_);
}

std::unique_ptr<ActionCodec> make_dct_codec(const nlohmann::json& options) {
  return std::make_unique<DctCodec>(options);
}

std::unique_ptr<ActionCodec> load_dct_codec(const CheckpointReader& reader) {
  return DctCodec::from_checkpoint(reader);
}

}  // namespace trajcat::codec
