#include "data/zarr_codecs.h"

#include <blosc.h>
#include <zlib.h>
#include <zstd.h>

#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

std::string decode_blosc(const std::string& stored, int64_t expected, const std::string& where) {
  TRAJCAT_CHECK(stored.size() >= BLOSC_MIN_HEADER_LENGTH,
                "'{}': truncated blosc chunk: {} bytes, expected at least the {}-byte header",
                where, stored.size(), BLOSC_MIN_HEADER_LENGTH);
  size_t nbytes = 0, cbytes = 0, blocksize = 0;
  blosc_cbuffer_sizes(stored.data(), &nbytes, &cbytes, &blocksize);
  TRAJCAT_CHECK(cbytes == stored.size(),
                "'{}': corrupted or truncated blosc chunk: header says {} compressed bytes, file "
                "has {}",
                where, cbytes, stored.size());
  // The header's size field is 32-bit signed: print it signed (a corrupt one is negative).
  TRAJCAT_CHECK(blosc_cbuffer_validate(stored.data(), stored.size(), &nbytes) == 0,
                "'{}': corrupted blosc header (decoded size {} bytes)", where,
                static_cast<int32_t>(static_cast<uint32_t>(nbytes)));
  TRAJCAT_CHECK(static_cast<int64_t>(nbytes) == expected,
                "'{}': blosc chunk decodes to {} bytes, expected {} (chunk shape x dtype size)",
                where, static_cast<int32_t>(static_cast<uint32_t>(nbytes)), expected);
  std::string out(static_cast<size_t>(expected), '\0');
  int got = blosc_decompress_ctx(stored.data(), out.data(), out.size(), 1);
  TRAJCAT_CHECK(got >= 0, "'{}': corrupted blosc chunk (blosc error {})", where, got);
  TRAJCAT_CHECK(got == expected, "'{}': blosc chunk decoded to {} bytes, expected {}", where, got,
                expected);
  return out;
}

// zlib (window_bits 15) or gzip (15 + 16) into a buffer of exactly `expected` bytes.
std::string decode_inflate(const std::string& stored, int64_t expected, bool gzip,
                           const std::string& where) {
  const char* name = gzip ? "gzip" : "zlib";
  TRAJCAT_CHECK(stored.size() <= static_cast<size_t>(zarr_max_chunk_bytes()) * 2,
                "'{}': {} chunk of {} bytes is too large", where, name, stored.size());
  z_stream z{};
  TRAJCAT_CHECK(inflateInit2(&z, gzip ? 15 + 16 : 15) == Z_OK, "'{}': cannot start {} decoder",
                where, name);
  std::string out(static_cast<size_t>(expected), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(stored.data()));
  z.avail_in = static_cast<uInt>(stored.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  int rc = inflate(&z, Z_FINISH);
  std::string message = z.msg ? z.msg : "";
  uLong total_out = z.total_out;
  uInt left_in = z.avail_in;
  uInt left_out = z.avail_out;
  inflateEnd(&z);
  if (rc == Z_STREAM_END) {
    TRAJCAT_CHECK(static_cast<int64_t>(total_out) == expected,
                  "'{}': {} chunk decodes to {} bytes, expected {}", where, name, total_out,
                  expected);
    TRAJCAT_CHECK(left_in == 0, "'{}': {} chunk has {} trailing bytes after the stream", where,
                  name, left_in);
    return out;
  }
  TRAJCAT_CHECK(rc != Z_DATA_ERROR && rc != Z_NEED_DICT, "'{}': corrupted {} chunk: {}", where,
                name, message.empty() ? "invalid data" : message);
  TRAJCAT_CHECK(left_out != 0 || left_in == 0,
                "'{}': {} chunk decodes to more than the expected {} bytes", where, name, expected);
  fail("'{}': truncated {} chunk: stream ended after {} of {} bytes", where, name, total_out,
       expected);
}

std::string decode_zstd(const std::string& stored, int64_t expected, const std::string& where) {
  unsigned long long size = ZSTD_getFrameContentSize(stored.data(), stored.size());
  TRAJCAT_CHECK(size != ZSTD_CONTENTSIZE_ERROR, "'{}': not a zstd frame (corrupted or truncated)",
                where);
  TRAJCAT_CHECK(size == ZSTD_CONTENTSIZE_UNKNOWN || size <= static_cast<uint64_t>(expected),
                "'{}': zstd chunk decodes to {} bytes, expected {}", where, size, expected);
  std::string out(static_cast<size_t>(expected), '\0');
  size_t got = ZSTD_decompress(out.data(), out.size(), stored.data(), stored.size());
  TRAJCAT_CHECK(!ZSTD_isError(got), "'{}': corrupted zstd chunk: {}", where,
                ZSTD_getErrorName(got));
  TRAJCAT_CHECK(static_cast<int64_t>(got) == expected,
                "'{}': zstd chunk decodes to {} bytes, expected {}", where, got, expected);
  return out;
}

}  // namespace

int64_t zarr_max_chunk_bytes() { return BLOSC_MAX_BUFFERSIZE; }

std::string decode_zarr_chunk(ZarrCompressor compressor, const std::string& stored,
                              int64_t expected_bytes, const std::string& where) {
  TRAJCAT_CHECK(expected_bytes > 0 && expected_bytes <= zarr_max_chunk_bytes(),
                "'{}': decoded chunk size {} bytes is out of range (1..{})", where, expected_bytes,
                zarr_max_chunk_bytes());
  switch (compressor) {
    case ZarrCompressor::kNone:
      TRAJCAT_CHECK(static_cast<int64_t>(stored.size()) == expected_bytes,
                    "'{}': uncompressed chunk has {} bytes, expected {}", where, stored.size(),
                    expected_bytes);
      return stored;
    case ZarrCompressor::kBlosc:
      return decode_blosc(stored, expected_bytes, where);
    case ZarrCompressor::kZlib:
      return decode_inflate(stored, expected_bytes, false, where);
    case ZarrCompressor::kGzip:
      return decode_inflate(stored, expected_bytes, true, where);
    case ZarrCompressor::kZstd:
      return decode_zstd(stored, expected_bytes, where);
  }
  fail("'{}': unknown compressor", where);
}

}  // namespace trajcat::data
