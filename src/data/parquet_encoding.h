#pragma once
// Internal: Parquet value encodings. PLAIN values of each physical type and the RLE /
// bit-packed hybrid used for levels, dictionary indices and RLE booleans. Decoders read only
// within the bytes given and throw trajcat::Error (without file context; the caller adds it).

#include <cstddef>
#include <cstdint>
#include <vector>

#include "data/parquet_backend.h"

namespace trajcat::data {

/// Bits needed to store values 0..max_value.
int bit_width_for(int64_t max_value);

/// Decodes `count` values of the RLE / bit-packed hybrid with `bit_width` (0..32) from
/// data[0, size), appending to `out`. Throws when the runs end early or overrun the data.
void decode_rle_hybrid(const uint8_t* data, size_t size, int bit_width, int64_t count,
                       std::vector<uint32_t>* out);

/// Decodes `count` PLAIN values of `type` (type_length for FIXED_LEN_BYTE_ARRAY), appending to
/// the matching vector of `out`. Returns the bytes consumed.
size_t decode_plain(const uint8_t* data, size_t size, ParquetType type, int type_length,
                    int64_t count, ParquetValues* out);

}  // namespace trajcat::data
