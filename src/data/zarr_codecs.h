#pragma once
// Chunk decompression for the zarr v2 reader (private to trajcat_data).

#include <cstdint>
#include <string>

#include "trajcat/data/zarr_array.h"

namespace trajcat::data {

/// Largest decoded chunk accepted (blosc's own limit, about 2 GiB).
int64_t zarr_max_chunk_bytes();

/// Decodes one stored chunk into exactly `expected_bytes` bytes. The decoded size is checked
/// against `expected_bytes` before anything is allocated where the codec records it (blosc,
/// zstd) and bounded while decoding otherwise (zlib, gzip). `where` (the chunk file) leads every
/// error message. Throws trajcat::Error on truncated, corrupted or wrongly sized data.
std::string decode_zarr_chunk(ZarrCompressor compressor, const std::string& stored,
                              int64_t expected_bytes, const std::string& where);

}  // namespace trajcat::data
