#include "data/parquet_codec.h"

#include <snappy-c.h>
#include <zlib.h>
#include <zstd.h>

#include <climits>

#include "data/parquet_metadata.h"
#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

std::vector<uint8_t> snappy_decompress(const uint8_t* data, size_t size, size_t expected) {
  size_t length = 0;
  const char* in = reinterpret_cast<const char*>(data);
  if (snappy_uncompressed_length(in, size, &length) != SNAPPY_OK) {
    fail("SNAPPY data has a corrupt length header");
  }
  if (length != expected) {
    fail("SNAPPY data decompresses to {} bytes, the page header says {}", length, expected);
  }
  std::vector<uint8_t> out(expected);
  size_t out_length = expected;
  if (snappy_uncompress(in, size, reinterpret_cast<char*>(out.data()), &out_length) != SNAPPY_OK ||
      out_length != expected) {
    fail("SNAPPY data is corrupt");
  }
  return out;
}

std::vector<uint8_t> zstd_decompress(const uint8_t* data, size_t size, size_t expected) {
  unsigned long long claimed = ZSTD_getFrameContentSize(data, size);
  if (claimed == ZSTD_CONTENTSIZE_ERROR) fail("ZSTD data is not a zstd frame");
  if (claimed != ZSTD_CONTENTSIZE_UNKNOWN && claimed > expected) {
    fail("ZSTD data claims {} bytes, the page header says {}", claimed, expected);
  }
  std::vector<uint8_t> out(expected);
  size_t n = ZSTD_decompress(out.data(), out.size(), data, size);
  if (ZSTD_isError(n)) fail("ZSTD data is corrupt: {}", ZSTD_getErrorName(n));
  if (n != expected)
    fail("ZSTD data decompresses to {} bytes, the page header says {}", n, expected);
  return out;
}

std::vector<uint8_t> gzip_decompress(const uint8_t* data, size_t size, size_t expected) {
  if (size >= UINT_MAX || expected >= UINT_MAX) fail("GZIP page larger than 4 GiB");
  std::vector<uint8_t> out(expected + 1);  // one spare byte detects output past `expected`
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) fail("GZIP: zlib initialisation failed");  // gzip|zlib
  zs.next_in = const_cast<Bytef*>(data);
  zs.avail_in = static_cast<uInt>(size);
  zs.next_out = out.data();
  zs.avail_out = static_cast<uInt>(out.size());
  int rc = inflate(&zs, Z_FINISH);
  size_t produced = zs.total_out;
  inflateEnd(&zs);
  if (produced > expected) {
    fail("GZIP data decompresses to more than the page header's {} bytes", expected);
  }
  if (rc != Z_STREAM_END) fail("GZIP data is corrupt or truncated (zlib status {})", rc);
  if (produced != expected) {
    fail("GZIP data decompresses to {} bytes, the page header says {}", produced, expected);
  }
  out.resize(expected);
  return out;
}

}  // namespace

bool codec_supported(int32_t codec) {
  return codec == kCodecUncompressed || codec == kCodecSnappy || codec == kCodecGzip ||
         codec == kCodecZstd;
}

std::vector<uint8_t> decompress(int32_t codec, const uint8_t* data, size_t size,
                                size_t expected_size) {
  switch (codec) {
    case kCodecUncompressed:
      if (size != expected_size) {
        fail("uncompressed page holds {} bytes, its header says {}", size, expected_size);
      }
      return std::vector<uint8_t>(data, data + size);
    case kCodecSnappy:
      return snappy_decompress(data, size, expected_size);
    case kCodecZstd:
      return zstd_decompress(data, size, expected_size);
    case kCodecGzip:
      return gzip_decompress(data, size, expected_size);
    default:
      fail("compression codec {} is not supported", codec_name(codec));
  }
}

}  // namespace trajcat::data
