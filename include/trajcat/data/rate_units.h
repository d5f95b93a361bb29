#pragma once
/// Rate-free units for per-step delta action dimensions.
///
/// A delta dimension (ActionKind::kDelta) holds the motion over one control step, so the same
/// motion recorded at 50 Hz has values 5× smaller than at 10 Hz, and one normalizer fitted on
/// several rates pooled gives the high rates a small part of its range. RateUnits expresses
/// such dimensions per second instead: v = a · fs (a velocity, data units per second), and back
/// a = v / fs. Absolute and gripper dimensions are left as recorded. Applied before the
/// normalizer on the way in and after it on the way out, so a codec trained over many rates sees
/// every rate's motion on one scale.
///
/// The identity (default-constructed, or built from kinds with no delta dimension) leaves every
/// value unchanged; it is what tokenizers written before this existed read back as.
///
/// Irregular logs (episodes with timestamps) use their nominal rate fs.

#include <cstdint>
#include <vector>

#include <nlohmann/json_fwd.hpp>

#include "trajcat/data/episode.h"

namespace trajcat::data {

class RateUnits {
 public:
  /// The identity: no dimension rescaled.
  RateUnits() = default;
  /// Per-second units for the delta dimensions of an action of `dim` dimensions whose kinds are
  /// `kinds` (size dim, or empty: all absolute, the identity). Throws trajcat::Error when the
  /// sizes disagree.
  static RateUnits per_second(const std::vector<ActionKind>& kinds, int64_t dim);

  /// True when no dimension is rescaled.
  bool identity() const;
  /// [D] true where the dimension is stored per second; empty for the default identity.
  const std::vector<bool>& per_second_dims() const { return per_second_; }

  /// In place on `rows` contiguous rows of `dim` floats recorded at fs Hz: per-second dims × fs.
  /// Throws trajcat::Error when fs is not a positive finite rate or dim differs from the units'
  /// (the identity accepts any dim).
  void to_rate_free(float* values, int64_t rows, int64_t dim, double fs) const;
  /// The inverse: per-second dims ÷ fs.
  void from_rate_free(float* values, int64_t rows, int64_t dim, double fs) const;
  /// The same on a batch of `chunks` contiguous chunks of `steps` rows each ([chunks, steps,
  /// dim]), chunk b recorded at fs[b] Hz.
  void chunks_to_rate_free(float* values, int64_t chunks, int64_t steps, int64_t dim,
                           const float* fs) const;
  void chunks_from_rate_free(float* values, int64_t chunks, int64_t steps, int64_t dim,
                             const float* fs) const;
  /// `episode` with its actions in rate-free units at its own rate.
  Episode to_rate_free(Episode episode) const;

  /// {"format": "trajcat.rate_units", "version": 1, "per_second": [bool × D]}.
  nlohmann::json to_json() const;
  /// Validates format, version and the array; throws trajcat::Error naming the field.
  static RateUnits from_json(const nlohmann::json& json);

 private:
  void scale(float* values, int64_t rows, int64_t dim, double factor) const;

  std::vector<bool> per_second_;
};

}  // namespace trajcat::data
