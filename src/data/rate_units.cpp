#include "trajcat/data/rate_units.h"

#include <algorithm>
#include <cmath>

#include <nlohmann/json.hpp>

#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {
constexpr const char* kFormat = "trajcat.rate_units";
constexpr int kVersion = 1;
}  // namespace

RateUnits RateUnits::per_second(const std::vector<ActionKind>& kinds, int64_t dim) {
  TRAJCAT_CHECK(kinds.empty() || static_cast<int64_t>(kinds.size()) == dim,
                "rate units: {} action kinds for {} action dimensions", kinds.size(), dim);
  RateUnits units;
  if (kinds.empty()) return units;
  units.per_second_.resize(kinds.size());
  for (size_t d = 0; d < kinds.size(); ++d) units.per_second_[d] = kinds[d] == ActionKind::kDelta;
  return units;
}

bool RateUnits::identity() const {
  return std::none_of(per_second_.begin(), per_second_.end(), [](bool b) { return b; });
}

void RateUnits::scale(float* values, int64_t rows, int64_t dim, double factor) const {
  if (identity()) return;
  TRAJCAT_CHECK(dim == static_cast<int64_t>(per_second_.size()),
                "rate units: values have {} action dimensions, the rate units {}", dim,
                per_second_.size());
  const auto f = static_cast<float>(factor);
  for (int64_t r = 0; r < rows; ++r) {
    float* row = values + r * dim;
    for (int64_t d = 0; d < dim; ++d) {
      if (per_second_[static_cast<size_t>(d)]) row[d] *= f;
    }
  }
}

void RateUnits::to_rate_free(float* values, int64_t rows, int64_t dim, double fs) const {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "rate units: impossible rate {} Hz", fs);
  scale(values, rows, dim, fs);
}

void RateUnits::from_rate_free(float* values, int64_t rows, int64_t dim, double fs) const {
  TRAJCAT_CHECK(std::isfinite(fs) && fs > 0, "rate units: impossible rate {} Hz", fs);
  scale(values, rows, dim, 1.0 / fs);
}

void RateUnits::chunks_to_rate_free(float* values, int64_t chunks, int64_t steps, int64_t dim,
                                    const float* fs) const {
  if (identity()) return;
  for (int64_t b = 0; b < chunks; ++b) to_rate_free(values + b * steps * dim, steps, dim, fs[b]);
}

void RateUnits::chunks_from_rate_free(float* values, int64_t chunks, int64_t steps, int64_t dim,
                                      const float* fs) const {
  if (identity()) return;
  for (int64_t b = 0; b < chunks; ++b) from_rate_free(values + b * steps * dim, steps, dim, fs[b]);
}

Episode RateUnits::to_rate_free(Episode episode) const {
  to_rate_free(episode.actions.values.data(), episode.actions.rows, episode.actions.cols,
               episode.fs);
  return episode;
}

nlohmann::json RateUnits::to_json() const {
  return {{"format", kFormat}, {"version", kVersion}, {"per_second", per_second_}};
}

RateUnits RateUnits::from_json(const nlohmann::json& json) {
  TRAJCAT_CHECK(json.is_object(), "rate units: expected a JSON object");
  TRAJCAT_CHECK(json.value("format", "") == kFormat, "rate units: 'format' is not '{}'", kFormat);
  TRAJCAT_CHECK(json.contains("version") && json.at("version").is_number_integer() &&
                    json.at("version").get<int>() == kVersion,
                "rate units: unsupported 'version' (expected {})", kVersion);
  TRAJCAT_CHECK(json.contains("per_second") && json.at("per_second").is_array(),
                "rate units: 'per_second' must be an array of booleans");
  RateUnits units;
  for (const auto& v : json.at("per_second")) {
    TRAJCAT_CHECK(v.is_boolean(), "rate units: 'per_second' holds a non-boolean {}", v.dump());
    units.per_second_.push_back(v.get<bool>());
  }
  return units;
}

}  // namespace trajcat::data
