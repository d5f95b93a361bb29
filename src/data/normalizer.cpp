#include "trajcat/data/normalizer.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include <nlohmann/json.hpp>

#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

using Json = nlohmann::json;
constexpr const char* kFormat = "trajcat.normalizer";
constexpr int kVersion = 1;

void check_options(const NormalizerOptions& o) {
  TRAJCAT_CHECK(o.low_quantile >= 0 && o.low_quantile < o.high_quantile && o.high_quantile <= 1,
                "normalizer: quantiles must satisfy 0 <= low < high <= 1, got low {} high {}",
                o.low_quantile, o.high_quantile);
  TRAJCAT_CHECK(std::isfinite(o.epsilon) && o.epsilon > 0,
                "normalizer: epsilon must be positive and finite, got {}", o.epsilon);
}

/// Names array i's location in error messages (an episode, or "array i").
using Namer = std::function<std::string(size_t)>;

/// Fits the statistics and returns them as normalizer JSON, so construction always goes through
/// from_json's validation.
Json fit_json(const std::vector<const Array2f*>& arrays, const Namer& name,
              const NormalizerOptions& options) {
  check_options(options);
  TRAJCAT_CHECK(!arrays.empty(), "normalizer fit: no arrays (empty dataset)");
  const int64_t D = arrays.front()->cols;
  int64_t n = 0;
  for (size_t i = 0; i < arrays.size(); ++i) {
    const Array2f& a = *arrays[i];
    TRAJCAT_CHECK(a.cols == D, "normalizer fit: {} has dimension {}, expected {} (as {})", name(i),
                  a.cols, D, name(0));
    TRAJCAT_CHECK(a.values.size() == static_cast<size_t>(a.rows * a.cols),
                  "normalizer fit: {} buffer holds {} values, expected {}x{}", name(i),
                  a.values.size(), a.rows, a.cols);
    for (int64_t t = 0; t < a.rows; ++t) {
      for (int64_t d = 0; d < D; ++d) {
        float v = a.at(t, d);
        if (!std::isfinite(v)) {
          fail("normalizer fit: {} step {} dimension {} is {}", name(i), t, d,
               std::isnan(v) ? "NaN" : "Inf");
        }
      }
    }
    n += a.rows;
  }
  TRAJCAT_CHECK(n > 0 && D > 0, "normalizer fit: no action frames to fit (got {} x {})", n, D);

  Json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["mode"] = to_string(options.mode);
  j["low_quantile"] = options.low_quantile;
  j["high_quantile"] = options.high_quantile;
  j["epsilon"] = options.epsilon;
  j["clip"] = options.clip;
  j["dim"] = D;
  j["count"] = n;
  std::vector<double> low, high, mean, stddev;
  std::vector<float> column(static_cast<size_t>(n));
  for (int64_t d = 0; d < D; ++d) {
    size_t at = 0;
    for (const Array2f* a : arrays) {
      for (int64_t t = 0; t < a->rows; ++t) column[at++] = a->at(t, d);
    }
    double sum = 0;
    for (float v : column) sum += v;
    double m = sum / static_cast<double>(n);
    double sq = 0;
    for (float v : column) sq += (v - m) * (v - m);
    mean.push_back(m);
    stddev.push_back(std::sqrt(sq / static_cast<double>(n)));
    low.push_back(quantile(column, options.low_quantile));
    high.push_back(quantile(column, options.high_quantile));
  }
  j["low"] = low;
  j["high"] = high;
  j["mean"] = mean;
  j["std"] = stddev;
  return j;
}

}  // namespace

const char* to_string(NormMode mode) {
  return mode == NormMode::kQuantile ? "quantile" : "mean_std";
}

NormMode parse_norm_mode(const std::string& text) {
  if (text == "quantile") return NormMode::kQuantile;
  if (text == "mean_std") return NormMode::kMeanStd;
  fail("unknown normalization mode '{}': expected quantile or mean_std", text);
}

double quantile(std::vector<float>& values, double q) {
  TRAJCAT_CHECK(!values.empty(), "quantile of an empty set");
  TRAJCAT_CHECK(q >= 0 && q <= 1, "quantile: q must be in [0, 1], got {}", q);
  double h = static_cast<double>(values.size() - 1) * q;
  size_t k = static_cast<size_t>(std::floor(h));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  double lo = values[k];
  if (k + 1 >= values.size() || h == static_cast<double>(k)) return lo;
  // After nth_element everything past k is >= v_k; the next order statistic is their minimum.
  double hi = *std::min_element(values.begin() + static_cast<std::ptrdiff_t>(k + 1), values.end());
  return lo + (h - static_cast<double>(k)) * (hi - lo);
}

Normalizer Normalizer::fit(const Dataset& dataset, const NormalizerOptions& options) {
  std::vector<const Array2f*> arrays;
  for (const auto& e : dataset.episodes) arrays.push_back(&e.actions);
  return from_json(fit_json(
      arrays, [&](size_t i) { return dataset.episodes[i].where(); }, options));
}

Normalizer Normalizer::fit(const std::vector<const Array2f*>& arrays,
                           const NormalizerOptions& options) {
  return from_json(fit_json(
      arrays, [](size_t i) { return fmt::format("array {}", i); }, options));
}

void Normalizer::check_dim(int64_t cols, const char* what) const {
  TRAJCAT_CHECK(dim() > 0, "{}: normalizer has not been fitted", what);
  TRAJCAT_CHECK(cols == dim(), "{}: array has dimension {}, normalizer was fitted for {}", what,
                cols, dim());
}

void Normalizer::normalize(Array2f& values) const {
  check_dim(values.cols, "normalize");
  normalize(values.values.data(), values.rows);
}

void Normalizer::denormalize(Array2f& values) const {
  check_dim(values.cols, "denormalize");
  denormalize(values.values.data(), values.rows);
}

void Normalizer::normalize(float* values, int64_t rows) const {
  check_dim(dim(), "normalize");
  const int64_t D = dim();
  for (int64_t d = 0; d < D; ++d) {
    const size_t i = static_cast<size_t>(d);
    if (options_.mode == NormMode::kQuantile) {
      const double range = high_[i] - low_[i];
      for (int64_t r = 0; r < rows; ++r) {
        float& v = values[r * D + d];
        v = range <= options_.epsilon
                ? 0.0f
                : static_cast<float>(options_.clip
                                         ? std::clamp(2.0 * (v - low_[i]) / range - 1.0, -1.0, 1.0)
                                         : 2.0 * (v - low_[i]) / range - 1.0);
      }
    } else {
      const double s = std::max(std_[i], options_.epsilon);
      for (int64_t r = 0; r < rows; ++r) {
        float& v = values[r * D + d];
        v = static_cast<float>((v - mean_[i]) / s);
      }
    }
  }
}

void Normalizer::denormalize(float* values, int64_t rows) const {
  check_dim(dim(), "denormalize");
  const int64_t D = dim();
  for (int64_t d = 0; d < D; ++d) {
    const size_t i = static_cast<size_t>(d);
    if (options_.mode == NormMode::kQuantile) {
      const double range = high_[i] - low_[i];
      for (int64_t r = 0; r < rows; ++r) {
        float& v = values[r * D + d];
        v = range <= options_.epsilon
                ? static_cast<float>(0.5 * (low_[i] + high_[i]))
                : static_cast<float>(
                      low_[i] +
                      ((options_.clip ? std::clamp<double>(v, -1.0, 1.0) : double{v}) + 1.0) * 0.5 *
                          range);
      }
    } else {
      const double s = std::max(std_[i], options_.epsilon);
      for (int64_t r = 0; r < rows; ++r) {
        float& v = values[r * D + d];
        v = static_cast<float>(mean_[i] + v * s);
      }
    }
  }
}

std::vector<double> Normalizer::scale() const {
  std::vector<double> out;
  for (int64_t d = 0; d < dim(); ++d) {
    const size_t i = static_cast<size_t>(d);
    if (options_.mode == NormMode::kQuantile) {
      const double range = high_[i] - low_[i];
      out.push_back(range <= options_.epsilon ? 0.0 : 2.0 / range);
    } else {
      out.push_back(1.0 / std::max(std_[i], options_.epsilon));
    }
  }
  return out;
}

Normalizer Normalizer::with_clip(bool clip) const {
  Normalizer copy = *this;
  copy.options_.clip = clip;
  return copy;
}

Json Normalizer::to_json() const {
  Json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["mode"] = to_string(options_.mode);
  j["low_quantile"] = options_.low_quantile;
  j["high_quantile"] = options_.high_quantile;
  j["epsilon"] = options_.epsilon;
  j["clip"] = options_.clip;
  j["dim"] = dim();
  j["count"] = count_;
  j["low"] = low_;
  j["high"] = high_;
  j["mean"] = mean_;
  j["std"] = std_;
  return j;
}

namespace {

const Json& field(const Json& j, const char* key) {
  TRAJCAT_CHECK(j.is_object(), "normalizer JSON: expected an object, got {}", j.type_name());
  auto it = j.find(key);
  TRAJCAT_CHECK(it != j.end(), "normalizer JSON: field '{}' is missing", key);
  return *it;
}

double number(const Json& j, const char* key) {
  const Json& v = field(j, key);
  TRAJCAT_CHECK(v.is_number(), "normalizer JSON: field '{}' must be a number, got {}", key,
                v.type_name());
  double x = v.get<double>();
  TRAJCAT_CHECK(std::isfinite(x), "normalizer JSON: field '{}' is not finite", key);
  return x;
}

int64_t integer(const Json& j, const char* key) {
  const Json& v = field(j, key);
  TRAJCAT_CHECK(v.is_number_integer(), "normalizer JSON: field '{}' must be an integer, got {}",
                key, v.type_name());
  return v.get<int64_t>();
}

std::vector<double> numbers(const Json& j, const char* key, int64_t dim) {
  const Json& v = field(j, key);
  TRAJCAT_CHECK(v.is_array(), "normalizer JSON: field '{}' must be an array, got {}", key,
                v.type_name());
  TRAJCAT_CHECK(static_cast<int64_t>(v.size()) == dim,
                "normalizer JSON: field '{}' has {} values, expected dim = {}", key, v.size(), dim);
  std::vector<double> out;
  for (size_t i = 0; i < v.size(); ++i) {
    TRAJCAT_CHECK(v[i].is_number(), "normalizer JSON: {}[{}] must be a number, got {}", key, i,
                  v[i].type_name());
    double x = v[i].get<double>();
    TRAJCAT_CHECK(std::isfinite(x), "normalizer JSON: {}[{}] is not finite", key, i);
    out.push_back(x);
  }
  return out;
}

}  // namespace

Normalizer Normalizer::from_json(const Json& j) {
  const Json& format = field(j, "format");
  TRAJCAT_CHECK(format.is_string() && format.get<std::string>() == kFormat,
                "normalizer JSON: field 'format' must be \"{}\", got {}", kFormat, format.dump());
  int64_t version = integer(j, "version");
  TRAJCAT_CHECK(version == kVersion, "normalizer JSON: unsupported version {}, expected {}",
                version, kVersion);
  const Json& mode = field(j, "mode");
  TRAJCAT_CHECK(mode.is_string(), "normalizer JSON: field 'mode' must be a string, got {}",
                mode.type_name());
  Normalizer n;
  n.options_.mode = parse_norm_mode(mode.get<std::string>());
  n.options_.low_quantile = number(j, "low_quantile");
  n.options_.high_quantile = number(j, "high_quantile");
  n.options_.epsilon = number(j, "epsilon");
  if (j.contains("clip")) {
    TRAJCAT_CHECK(j["clip"].is_boolean(), "normalizer JSON: field 'clip' must be a boolean, got {}",
                  j["clip"].type_name());
    n.options_.clip = j["clip"].get<bool>();
  } else {
    n.options_.clip = true;  // written before the field existed, when every fit clipped
  }
  check_options(n.options_);
  int64_t dim = integer(j, "dim");
  TRAJCAT_CHECK(dim >= 1, "normalizer JSON: field 'dim' must be >= 1, got {}", dim);
  n.count_ = integer(j, "count");
  TRAJCAT_CHECK(n.count_ >= 1, "normalizer JSON: field 'count' must be >= 1, got {}", n.count_);
  n.low_ = numbers(j, "low", dim);
  n.high_ = numbers(j, "high", dim);
  n.mean_ = numbers(j, "mean", dim);
  n.std_ = numbers(j, "std", dim);
  for (int64_t d = 0; d < dim; ++d) {
    const size_t i = static_cast<size_t>(d);
    TRAJCAT_CHECK(n.low_[i] <= n.high_[i], "normalizer JSON: dimension {}: low {} > high {}", d,
                  n.low_[i], n.high_[i]);
    TRAJCAT_CHECK(n.std_[i] >= 0, "normalizer JSON: dimension {}: std {} is negative", d,
                  n.std_[i]);
  }
  return n;
}

void Normalizer::save(const std::string& path) const {
  check_dim(dim(), "normalizer save");
  write_file_atomic(path, to_json().dump(2) + "\n");
}

Normalizer Normalizer::load(const std::string& path) {
  std::string text = read_file(path);
  Json j = Json::parse(text, nullptr, /*allow_exceptions=*/false);
  TRAJCAT_CHECK(!j.is_discarded(), "{}: not valid JSON (normalizer statistics)", path);
  try {
    return from_json(j);
  } catch (const Error& e) {
    fail("{}: {}", path, e.what());
  }
}

}  // namespace trajcat::data
