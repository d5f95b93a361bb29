#include "codec/baseline_support.h"

#include <cmath>

#include "trajcat/core/error.h"

namespace trajcat::codec::detail {

void check_option_range(const std::string& codec, const char* key, double value, double low,
                        double high) {
  TRAJCAT_CHECK(std::isfinite(value) && value >= low && value <= high,
                "{} codec: option '{}' must be in [{}, {}], got {}", codec, key, low, high, value);
}

void check_rate(const std::string& codec, double fs) {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0.0,
                "{} codec: rate fs must be positive and finite, got {}", codec, fs);
}

void check_steps(const std::string& codec, int64_t n) {
  TRAJCAT_CHECK(n >= 1 && n <= kMaxDecodeSteps, "{} codec: steps n must be in [1, {}], got {}",
                codec, kMaxDecodeSteps, n);
}

void check_fitted(const std::string& codec, bool fitted, const char* what) {
  TRAJCAT_CHECK(fitted, "{} codec: {}() called before fit()", codec, what);
}

void check_chunk(const std::string& codec, const data::Array2f& chunk, int64_t dim) {
  TRAJCAT_CHECK(chunk.rows >= 1, "{} codec: chunk has {} steps, need at least 1", codec,
                chunk.rows);
  TRAJCAT_CHECK(chunk.cols == dim, "{} codec: chunk has action dimension {}, expected {}", codec,
                chunk.cols, dim);
  TRAJCAT_CHECK(chunk.values.size() == static_cast<size_t>(chunk.rows * chunk.cols),
                "{} codec: chunk holds {} values, expected {} x {}", codec, chunk.values.size(),
                chunk.rows, chunk.cols);
  for (int64_t t = 0; t < chunk.rows; ++t) {
    for (int64_t d = 0; d < chunk.cols; ++d) {
      TRAJCAT_CHECK(std::isfinite(chunk.at(t, d)),
                    "{} codec: chunk value at step {} dim {} is not finite ({})", codec, t, d,
                    chunk.at(t, d));
    }
  }
}

int64_t check_continuous_code(const std::string& codec, const Code& code, int64_t rows,
                              int64_t dim) {
  TRAJCAT_CHECK(code.tokens.empty() && !code.values.empty(),
                "{} codec: expected a continuous code (values), got {} tokens and {} values", codec,
                code.tokens.size(), code.values.size());
  TRAJCAT_CHECK(code.shape.size() == 2 && code.shape[0] >= 1 && code.shape[1] == dim &&
                    (rows < 0 || code.shape[0] == rows),
                "{} codec: code shape must be {{{}, {}}}, got {}", codec,
                rows < 0 ? std::string("N") : std::to_string(rows), dim,
                nlohmann::json(code.shape).dump());
  TRAJCAT_CHECK(code.values.size() == static_cast<size_t>(code.shape[0] * code.shape[1]),
                "{} codec: code holds {} values, shape {} needs {}", codec, code.values.size(),
                nlohmann::json(code.shape).dump(), code.shape[0] * code.shape[1]);
  for (size_t i = 0; i < code.values.size(); ++i) {
    TRAJCAT_CHECK(std::isfinite(code.values[i]), "{} codec: code value {} is not finite ({})",
                  codec, i, code.values[i]);
  }
  return code.shape[0];
}

data::Normalizer fit_normalizer(const std::string& codec, const data::ChunkSampler& chunks) {
  try {
    // Unclipped: values beyond the training range must survive (raw is lossless).
    data::NormalizerOptions options;
    options.clip = false;
    return data::Normalizer::fit(chunks.dataset(), options);
  } catch (const Error& e) {
    fail("{} codec: cannot fit the normalizer: {}", codec, e.what());
  }
}

void put_normalizer(CheckpointWriter& writer, const data::Normalizer& normalizer) {
  writer.put_json("normalizer", normalizer.to_json());
}

data::Normalizer read_normalizer(const std::string& codec, const CheckpointReader& reader) {
  try {
    data::Normalizer normalizer = data::Normalizer::from_json(reader.json("normalizer"));
    TRAJCAT_CHECK(normalizer.dim() >= 1, "normalizer has no dimensions");
    return normalizer;
  } catch (const Error& e) {
    fail("{} codec: bad 'normalizer' section: {}", codec, e.what());
  }
}

nlohmann::json read_options(const CheckpointReader& reader) {
  const nlohmann::json& section = reader.json("codec");
  TRAJCAT_CHECK(section.is_object() && section.contains("options"),
                "'codec' section has no 'options'");
  return section.at("options");
}

}  // namespace trajcat::codec::detail
