#pragma once
// Internal: argument checks, option parsing and normalization shared by the baseline codecs
// (raw, dct, bspline, fast). Every failure is a trajcat::Error whose message starts with the
// codec's name ("dct codec: ...").
#include <cstdint>
#include <initializer_list>
#include <string>

#include <nlohmann/json.hpp>

#include "trajcat/codec/action_codec.h"
#include "trajcat/core/checkpoint_file.h"
#include "trajcat/core/field_list.h"
#include "trajcat/data/array.h"
#include "trajcat/data/chunk_sampler.h"
#include "trajcat/data/normalizer.h"

namespace trajcat::codec::detail {

/// Largest n decode() accepts (a guard against absurd allocations from a bad argument).
inline constexpr int64_t kMaxDecodeSteps = int64_t{1} << 22;

/// A baseline codec's options from JSON (null: all defaults), by the options struct's field list
/// (core/field_list.h): an unknown key, a wrong type or a non-integral count is a trajcat::Error
/// naming "<codec> codec options" and the field.
template <class Options>
Options parse_options(const std::string& codec, const nlohmann::json& options) {
  Options parsed;
  if (!options.is_null()) fields::read_json(parsed, options, codec + " codec options");
  return parsed;
}
/// Throws unless low ≤ value ≤ high (and value is finite), naming the codec and the option.
void check_option_range(const std::string& codec, const char* key, double value, double low,
                        double high);

/// fs > 0 and finite.
void check_rate(const std::string& codec, double fs);
/// 1 ≤ n ≤ kMaxDecodeSteps.
void check_steps(const std::string& codec, int64_t n);
void check_fitted(const std::string& codec, bool fitted, const char* what);
/// chunk is [N ≥ 1, dim] with N·dim values, all finite (first bad step and dim named).
void check_chunk(const std::string& codec, const data::Array2f& chunk, int64_t dim);
/// A continuous code of shape {rows, dim} (rows < 0: any rows ≥ 1) with finite values.
/// Returns its number of rows.
int64_t check_continuous_code(const std::string& codec, const Code& code, int64_t rows,
                              int64_t dim);

/// Per-dimension quantile normalizer over every frame of the sampler's training episodes.
data::Normalizer fit_normalizer(const std::string& codec, const data::ChunkSampler& chunks);
/// The "normalizer" section of a codec checkpoint.
void put_normalizer(CheckpointWriter& writer, const data::Normalizer& normalizer);
data::Normalizer read_normalizer(const std::string& codec, const CheckpointReader& reader);
/// The options stored in the "codec" section by ActionCodec::save().
nlohmann::json read_options(const CheckpointReader& reader);

}  // namespace trajcat::codec::detail
