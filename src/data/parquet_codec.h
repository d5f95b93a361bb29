#pragma once
// Internal: page decompression for the codecs trajcat's parquet reader supports.

#include <cstddef>
#include <cstdint>
#include <vector>

namespace trajcat::data {

/// True for UNCOMPRESSED, SNAPPY, GZIP and ZSTD.
bool codec_supported(int32_t codec);

/// Decompresses data[0, size) with `codec` into exactly `expected_size` bytes; throws
/// trajcat::Error (without file context) when the data is corrupt or its size differs.
std::vector<uint8_t> decompress(int32_t codec, const uint8_t* data, size_t size,
                                size_t expected_size);

}  // namespace trajcat::data
