#include <blosc.h>
#include <gtest/gtest.h>
#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/data/zarr_array.h"
#include "trajcat/data/zarr_dataset.h"

namespace trajcat::data {
namespace {

using testing::error_of;

namespace fs = std::filesystem;

// ---- writing synthetic zarr v2 arrays -------------------------------------------------------

std::string blosc_pack(const std::string& raw, int typesize, const char* cname) {
  std::string out(raw.size() + BLOSC_MAX_OVERHEAD, '\0');
  int n = blosc_compress_ctx(5, BLOSC_SHUFFLE, typesize, raw.size(), raw.data(), out.data(),
                             out.size(), cname, 0, 1);
  EXPECT_GT(n, 0);
  out.resize(static_cast<size_t>(n));
  return out;
}

std::string deflate_pack(const std::string& raw, bool gzip) {
  z_stream z{};
  EXPECT_EQ(deflateInit2(&z, 6, Z_DEFLATED, gzip ? 31 : 15, 8, Z_DEFAULT_STRATEGY), Z_OK);
  std::string out(deflateBound(&z, raw.size()) + 32, '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(raw.data()));
  z.avail_in = static_cast<uInt>(raw.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  EXPECT_EQ(deflate(&z, Z_FINISH), Z_STREAM_END);
  out.resize(z.total_out);
  deflateEnd(&z);
  return out;
}

std::string zstd_pack(const std::string& raw) {
  std::string out(ZSTD_compressBound(raw.size()), '\0');
  size_t n = ZSTD_compress(out.data(), out.size(), raw.data(), raw.size(), 3);
  EXPECT_FALSE(ZSTD_isError(n));
  out.resize(n);
  return out;
}

std::string pack(const std::string& codec, const std::string& raw, int typesize) {
  if (codec == "blosc") return blosc_pack(raw, typesize, "lz4");
  if (codec == "zlib") return deflate_pack(raw, false);
  if (codec == "gzip") return deflate_pack(raw, true);
  if (codec == "zstd") return zstd_pack(raw);
  return raw;
}

bool next_index(std::vector<int64_t>& i, const std::vector<int64_t>& limit) {
  for (size_t d = i.size(); d-- > 0;) {
    if (++i[d] < limit[d]) return true;
    i[d] = 0;
  }
  return false;
}

struct SyntheticArray {
  std::vector<int64_t> shape, chunks;
  std::string dtype = "<f4";  // "<f4" "<f8" ">f8" "<i8" "<i4" "|u1" "|b1"
  std::string codec = "";     // "" = uncompressed, blosc, zlib, gzip, zstd
  std::string fill = "0";     // JSON text of fill_value
  char separator = '.';
  std::vector<std::string> skip;  // chunk keys not written (read as fill_value)
};

// Stored bytes of element value v in the dtype (big-endian when dtype starts with '>').
std::string encode(const std::string& dtype, double v) {
  std::string b;
  auto put = [&](auto x) { b.assign(reinterpret_cast<const char*>(&x), sizeof(x)); };
  if (dtype.substr(1) == "f4") put(static_cast<float>(v));
  if (dtype.substr(1) == "f8") put(v);
  if (dtype.substr(1) == "i8") put(static_cast<int64_t>(v));
  if (dtype.substr(1) == "i4") put(static_cast<int32_t>(v));
  if (dtype.substr(1) == "u1") put(static_cast<uint8_t>(v));
  if (dtype.substr(1) == "b1") put(static_cast<uint8_t>(v != 0));
  if (dtype[0] == '>') std::reverse(b.begin(), b.end());
  return b;
}

// Writes <dir>/.zarray and every chunk of `values` (C order); edge chunks are padded to full
// size with 99 so that the reader must crop them.
void write_array(const std::string& dir, const SyntheticArray& a,
                 const std::vector<double>& values) {
  fs::create_directories(dir);
  std::string compressor = "null";
  if (a.codec == "blosc") {
    compressor = R"({"id": "blosc", "cname": "lz4", "clevel": 5, "shuffle": 1, "blocksize": 0})";
  } else if (!a.codec.empty()) {
    compressor = R"({"id": ")" + a.codec + R"(", "level": 5})";
  }
  auto dims = [](const std::vector<int64_t>& v) {
    std::string s = "[";
    for (size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + std::to_string(v[i]);
    return s + "]";
  };
  write_file_atomic(dir + "/.zarray",
                    "{\"zarr_format\": 2, \"shape\": " + dims(a.shape) +
                        ", \"chunks\": " + dims(a.chunks) + ", \"dtype\": \"" + a.dtype +
                        "\", \"compressor\": " + compressor + ", \"fill_value\": " + a.fill +
                        ", \"order\": \"C\", \"filters\": null, \"dimension_separator\": \"" +
                        a.separator + "\"}");
  const size_t rank = a.shape.size();
  std::vector<int64_t> grid(rank), c(rank, 0);
  for (size_t d = 0; d < rank; ++d) grid[d] = (a.shape[d] + a.chunks[d] - 1) / a.chunks[d];
  do {
    std::string key, raw;
    for (size_t d = 0; d < rank; ++d)
      key += (d ? std::string(1, a.separator) : "") + std::to_string(c[d]);
    std::vector<int64_t> p(rank, 0);
    do {
      bool inside = true;
      int64_t flat = 0;
      for (size_t d = 0; d < rank; ++d) {
        int64_t x = c[d] * a.chunks[d] + p[d];
        inside = inside && x < a.shape[d];
        flat = flat * a.shape[d] + x;
      }
      raw += encode(a.dtype, inside ? values[static_cast<size_t>(flat)] : 99.0);
    } while (next_index(p, a.chunks));
    if (std::find(a.skip.begin(), a.skip.end(), key) != a.skip.end()) continue;
    if (a.separator == '/') fs::create_directories(fs::path(dir + "/" + key).parent_path());
    write_file_atomic(dir + "/" + key, pack(a.codec, raw, std::stoi(a.dtype.substr(2))));
  } while (next_index(c, grid));
}

std::vector<double> ramp(int64_t n, double scale, double offset) {
  std::vector<double> v(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i)
    v[static_cast<size_t>(i)] = offset + scale * static_cast<double>(i);
  return v;
}

// A replay buffer: 3 episodes (4, 3, 5 steps), action [12, 3], obs [12, 2, 2], other [4].
std::string write_replay_buffer(const std::string& root, const std::string& zattrs = "{}") {
  fs::create_directories(root);
  write_file_atomic(root + "/.zgroup", R"({"zarr_format": 2})");
  write_file_atomic(root + "/.zattrs", zattrs);
  SyntheticArray ends{{3}, {2}, "<i8", "blosc"};
  write_array(root + "/meta/episode_ends", ends, {4, 7, 12});
  SyntheticArray action{{12, 3}, {5, 3}, "<f4", "blosc"};
  write_array(root + "/data/action", action, ramp(36, 0.5, 1.0));
  SyntheticArray obs{{12, 2, 2}, {5, 1, 2}, "<f8", "zlib"};
  write_array(root + "/data/obs", obs, ramp(48, -1.0, 0.0));
  SyntheticArray other{{4}, {4}, "<i4", ""};
  write_array(root + "/data/other", other, {1, 2, 3, 4});
  return root;
}

// ---- zarr arrays ----------------------------------------------------------------------------

TEST(ZarrArrayTest, ReadsEveryCodecWithEdgeChunksExactly) {
  testing::ScratchDir dir;
  for (std::string codec : {"", "blosc", "zlib", "gzip", "zstd"}) {
    for (std::string dtype : {"<f4", "<f8", ">f8", "<i8", "<i4", "|u1"}) {
      SCOPED_TRACE(codec + " " + dtype);
      SyntheticArray a{{7, 5, 3}, {3, 2, 2}, dtype, codec};
      std::string path = dir.file(codec + dtype);
      std::vector<double> values = ramp(105, dtype[1] == 'f' ? 0.25 : 1.0, dtype == "|u1" ? 0 : -7);
      write_array(path, a, values);
      ZarrArray<float> got = read_zarr_array_f32(path);
      ASSERT_EQ(got.shape, a.shape);
      ASSERT_EQ(got.values.size(), values.size());
      for (size_t i = 0; i < values.size(); ++i)
        ASSERT_EQ(got.values[i], static_cast<float>(values[i])) << i;
      if (dtype[1] != 'f') {
        ZarrArray<int64_t> ints = read_zarr_array_i64(path);
        for (size_t i = 0; i < values.size(); ++i)
          ASSERT_EQ(ints.values[i], static_cast<int64_t>(values[i]));
      }
    }
  }
}

TEST(ZarrArrayTest, MissingChunksHoldFillValue) {
  testing::ScratchDir dir;
  SyntheticArray a{{5, 4}, {2, 3}, "<f4", "blosc", "\"NaN\"", '/', {"1/1", "2/0"}};
  std::vector<double> values = ramp(20, 1.0, 0.0);
  write_array(dir.file("a"), a, values);
  ZarrArray<float> got = read_zarr_array_f32(dir.file("a"));
  for (int64_t r = 0; r < 5; ++r) {
    for (int64_t c = 0; c < 4; ++c) {
      bool missing = (r / 2 == 1 && c / 3 == 1) || (r / 2 == 2 && c / 3 == 0);
      float v = got.values[static_cast<size_t>(r * 4 + c)];
      if (missing) {
        EXPECT_TRUE(std::isnan(v)) << r << "," << c;
      } else {
        EXPECT_EQ(v, static_cast<float>(values[static_cast<size_t>(r * 4 + c)]));
      }
    }
  }
  // Nested chunks with no dimension_separator recorded (old NestedDirectoryStore).
  SyntheticArray nested{{3, 2}, {2, 2}, "<f4", "zstd", "0", '/'};
  write_array(dir.file("n"), nested, ramp(6, 1.0, 1.0));
  std::string zarray = read_file(dir.file("n/.zarray"));
  write_file_atomic(dir.file("n/.zarray"),
                    zarray.replace(zarray.find(", \"dimension_separator\""),
                                   std::string(", \"dimension_separator\": \"/\"").size(), ""));
  ASSERT_EQ(read_zarray_meta(dir.file("n")).dimension_separator, '.');
  EXPECT_EQ(read_zarr_array_f32(dir.file("n")).values, (std::vector<float>{1, 2, 3, 4, 5, 6}));
  SyntheticArray b{{6}, {4}, "<i8", "zlib", "-3", '.', {"1"}};
  write_array(dir.file("b"), b, ramp(6, 2.0, 0.0));
  EXPECT_EQ(read_zarr_array_i64(dir.file("b")).values, (std::vector<int64_t>{0, 2, 4, 6, -3, -3}));
  SyntheticArray c{{3}, {2}, "|b1", "", "true", '.', {"1"}};
  write_array(dir.file("c"), c, {0, 1, 0});
  EXPECT_EQ(read_zarr_array_i64(dir.file("c")).values, (std::vector<int64_t>{0, 1, 1}));
}

TEST(ZarrArrayTest, RejectsUnsupportedMetadataClearly) {
  auto meta_error = [](const std::string& text) {
    return error_of([&] { parse_zarray(text, "x/.zarray"); });
  };
  const std::string base = R"("shape": [4], "chunks": [2], "fill_value": 0, "filters": null)";
  EXPECT_NE(meta_error("{\"shape\": [4], ").find("x/.zarray': invalid JSON"), std::string::npos);
  EXPECT_NE(meta_error("{" + base + R"(, "dtype": "<f4", "order": "F"})").find("order 'F'"),
            std::string::npos);
  EXPECT_NE(meta_error("{" + base + R"(, "dtype": "<U8", "order": "C"})").find("dtype '<U8'"),
            std::string::npos);
  EXPECT_NE(meta_error("{" + base + R"(, "dtype": "<f2"})").find("not supported"),
            std::string::npos);
  EXPECT_NE(meta_error(R"({"shape": [4], "chunks": [0], "dtype": "<f4"})").find("'chunks'"),
            std::string::npos);
  EXPECT_NE(meta_error(R"({"shape": [4, 2], "chunks": [2], "dtype": "<f4"})").find("dimensions"),
            std::string::npos);
  EXPECT_NE(
      meta_error(R"({"shape": [4], "chunks": [2], "dtype": "<f4", "compressor": {"id": "lz4"}})")
          .find("compressor 'lz4'"),
      std::string::npos);
  EXPECT_NE(
      meta_error(R"({"shape": [4], "chunks": [2], "dtype": "<f4", "filters": [{"id": "delta"}]})")
          .find("filters"),
      std::string::npos);
  EXPECT_NE(meta_error(R"({"shape": [10000000000, 10000000000], "chunks": [1, 1], "dtype": "<f8"})")
                .find("shape is too large"),
            std::string::npos);
  EXPECT_NE(meta_error(R"({"shape": [4, 4], "chunks": [100000, 100000], "dtype": "<f8"})")
                .find("chunk is too large"),
            std::string::npos);
  EXPECT_NE(meta_error(R"({"shape": [4], "chunks": [2], "dtype": "<i4", "fill_value": "NaN"})")
                .find("does not fit"),
            std::string::npos);
  ZarrArrayMeta big = parse_zarray(R"({"shape": [2], "chunks": [2], "dtype": ">i8"})", "y");
  EXPECT_TRUE(big.dtype.big_endian);
  EXPECT_EQ(big.chunk_bytes(), 16);
}

TEST(ZarrArrayTest, CorruptChunksAreErrorsNamingTheChunkFile) {
  testing::ScratchDir dir;
  SyntheticArray a{{6, 2}, {4, 2}, "<f4", "blosc"};
  write_array(dir.file("a"), a, ramp(12, 1.0, 0.0));
  const std::string chunk = dir.file("a/0.0");
  const std::string good = read_file(chunk);

  write_file_atomic(chunk, good.substr(0, good.size() - 3));
  EXPECT_NE(error_of([&] {
              read_zarr_array_f32(dir.file("a"));
            }).find(chunk + "': corrupted or truncated blosc"),
            std::string::npos);
  write_file_atomic(chunk, good.substr(0, 5));
  EXPECT_NE(error_of([&] { read_zarr_array_f32(dir.file("a")); }).find("truncated blosc chunk"),
            std::string::npos);
  std::string flipped = good;
  flipped[4] = static_cast<char>(flipped[4] ^ 0x40);  // nbytes field of the blosc header
  write_file_atomic(chunk, flipped);
  EXPECT_NE(error_of([&] { read_zarr_array_f32(dir.file("a")); }).find(chunk), std::string::npos);

  SyntheticArray z{{6}, {4}, "<f8", "zlib"};
  write_array(dir.file("z"), z, ramp(6, 1.0, 0.0));
  std::string zgood = read_file(dir.file("z/0"));
  write_file_atomic(dir.file("z/0"), zgood.substr(0, zgood.size() / 2));
  EXPECT_NE(error_of([&] {
              read_zarr_array_f32(dir.file("z"));
            }).find(dir.file("z/0") + "': truncated zlib"),
            std::string::npos);

  SyntheticArray raw{{6}, {4}, "<f4", ""};
  write_array(dir.file("r"), raw, ramp(6, 1.0, 0.0));
  write_file_atomic(dir.file("r/1"), "abc");
  EXPECT_NE(error_of([&] { read_zarr_array_f32(dir.file("r")); }).find("has 3 bytes, expected 16"),
            std::string::npos);
  EXPECT_NE(error_of([&] { read_zarr_array_i64(dir.file("r")); }).find("float type"),
            std::string::npos);
  write_file_atomic(dir.file("r/.zarray"), "{\"shape\": [6]");
  EXPECT_NE(error_of([&] { read_zarr_array_f32(dir.file("r")); }).find(dir.file("r/.zarray")),
            std::string::npos);
}

// Seeded byte flips, truncations and extensions of one chunk: every result is either a
// trajcat::Error or an array of the declared shape, never a crash.
TEST(ZarrArrayTest, FuzzedChunksNeverCrash) {
  testing::ScratchDir dir;
  std::vector<std::pair<std::string, std::string>> arrays;  // (array dir, chunk file)
  for (std::string codec : {"blosc", "zlib", "gzip", "zstd", ""}) {
    SyntheticArray a{{50, 3}, {32, 3}, "<f4", codec};
    write_array(dir.file("f" + codec), a, ramp(150, 0.1, 0.0));
    arrays.emplace_back(dir.file("f" + codec), "0.0");
  }
  std::string pusht = testing::shared_data("pusht-zarr/pusht_cchi_v7_replay.zarr/data/action");
  if (!pusht.empty() && fs::exists(pusht)) {
    fs::create_directories(dir.file("pusht"));
    fs::copy_file(pusht + "/.zarray", dir.file("pusht/.zarray"));
    fs::copy_file(pusht + "/3.0", dir.file("pusht/3.0"));
    arrays.emplace_back(dir.file("pusht"), "3.0");
  }
  std::mt19937 rng(1234);
  int errors = 0, reads = 0;
  for (const auto& [array, key] : arrays) {
    const std::string chunk = array + "/" + key;
    const std::string good = read_file(chunk);
    const std::vector<int64_t> shape = read_zarray_meta(array).shape;
    for (int trial = 0; trial < 300; ++trial) {
      std::string bad = good;
      switch (rng() % 4) {
        case 0:
          bad.resize(rng() % good.size());
          break;
        case 1:
          bad += std::string(1 + rng() % 40, static_cast<char>(rng()));
          break;
        default:
          for (int k = 0, n = 1 + static_cast<int>(rng() % 4); k < n; ++k) {
            size_t at = rng() % std::min<size_t>(bad.size(), trial % 2 ? bad.size() : 16);
            bad[at] = static_cast<char>(bad[at] ^ (1u << (rng() % 8)));
          }
      }
      write_file_atomic(chunk, bad);
      try {
        ZarrArray<float> got = read_zarr_array_f32(array);
        ASSERT_EQ(got.shape, shape);
        ASSERT_EQ(static_cast<int64_t>(got.values.size()), shape[0] * shape[1]);
        ++reads;
      } catch (const Error& e) {
        ASSERT_NE(std::string(e.what()).find(chunk), std::string::npos) << e.what();
        ++errors;
      }
    }
  }
  std::printf("fuzzed chunks: %d errors, %d reads of the declared shape\n", errors, reads);
  EXPECT_GT(errors, 0);
}

// ---- replay buffers -------------------------------------------------------------------------

TEST(ZarrDatasetTest, ReadsSyntheticReplayBuffer) {
  testing::ScratchDir dir;
  std::string root = write_replay_buffer(dir.file("rb.zarr"), R"({"fs": 20})");
  Dataset ds = read_zarr(root, {});
  EXPECT_EQ(ds.format, "zarr");
  ASSERT_EQ(ds.episodes.size(), 3u);
  EXPECT_EQ(ds.num_frames(), 12);
  EXPECT_EQ(ds.action_dim(), 3);
  const Episode& e1 = ds.episodes[1];
  EXPECT_EQ(e1.num_frames(), 3);
  EXPECT_EQ(e1.index, 1);
  EXPECT_EQ(e1.source, root);
  EXPECT_EQ(e1.fs, 20.0);
  EXPECT_EQ(e1.actions.at(0, 0), 1.0f + 0.5f * 12);  // step 4, dim 0
  ASSERT_EQ(e1.observations.size(), 1u);             // "other" has 4 rows, not 12: skipped
  const Array2f& obs = e1.observations.at("obs");
  EXPECT_EQ(obs.cols, 4);
  EXPECT_EQ(obs.at(2, 3), -1.0f * (6 * 4 + 3));  // step 6, flat column 3
  ds.validate();

  LoadOptions sel;
  sel.episodes = EpisodeSelection::parse("2");
  sel.fs = 20;
  sel.load_observations = false;
  Dataset two = read_zarr(root, sel);
  ASSERT_EQ(two.episodes.size(), 1u);
  EXPECT_EQ(two.episodes[0].index, 2);
  EXPECT_EQ(two.episodes[0].actions.values, ds.episodes[2].actions.values);
  EXPECT_TRUE(two.episodes[0].observations.empty());

  LoadOptions wrong_rate;
  wrong_rate.fs = 15;
  EXPECT_NE(error_of([&] { read_zarr(root, wrong_rate); }).find("records fs 20"),
            std::string::npos);
  LoadOptions key;
  key.action_key = "obs";
  Dataset by_obs = read_zarr(root, key);
  EXPECT_EQ(by_obs.action_dim(), 4);
  EXPECT_EQ(by_obs.episodes[0].observations.count("action"), 1u);
}

// Camera frames: PushT's `img` in diffusion policy's replay buffer is float32 [N, 96, 96, 3]
// of values 0..255; bytes ('|u1') are read as they are.
TEST(ZarrDatasetTest, ImageArraysBecomeImageStreams) {
  testing::ScratchDir dir;
  std::string root = write_replay_buffer(dir.file("rb.zarr"), R"({"fs": 10})");
  std::vector<double> pixels(12 * 4 * 3 * 3);
  for (size_t k = 0; k < pixels.size(); ++k) pixels[k] = static_cast<double>(k % 256);
  write_array(root + "/data/img", {{12, 4, 3, 3}, {5, 4, 3, 3}, "<f4", "blosc"}, pixels);
  write_array(root + "/data/wrist", {{12, 4, 3, 1}, {4, 4, 3, 1}, "|u1", "zstd"},
              std::vector<double>(12 * 12, 9.0));
  Dataset ds = read_zarr(root, {});
  const Episode& e1 = ds.episodes[1];  // steps 4..6
  ASSERT_EQ(e1.images.count("img"), 1u);
  const ImageStream& img = e1.images.at("img");
  EXPECT_EQ(shape_text(img), "[3, 4, 3, 3]");
  EXPECT_EQ(img.pixels[0], static_cast<uint8_t>((4 * 36) % 256));
  EXPECT_EQ(e1.images.at("wrist").pixels, std::vector<uint8_t>(3 * 12, 9));
  EXPECT_EQ(e1.observations.count("img"), 0u);
  ds.validate();

  LoadOptions no_images;
  no_images.load_images = false;
  EXPECT_TRUE(read_zarr(root, no_images).episodes[0].images.empty());

  pixels[40] = 256.5;  // frame 0: not a pixel value
  write_array(root + "/data/img", {{12, 4, 3, 3}, {5, 4, 3, 3}, "<f4", "blosc"}, pixels);
  const std::string message = error_of([&] { read_zarr(root, {}); });
  EXPECT_NE(message.find("data/img"), std::string::npos) << message;
  EXPECT_NE(message.find("256.5"), std::string::npos) << message;
}

TEST(ZarrDatasetTest, RateComesFromOptionsOrIsAnError) {
  testing::ScratchDir dir;
  std::string root = write_replay_buffer(dir.file("rb.zarr"));
  EXPECT_NE(
      error_of([&] { read_zarr(root, {}); }).find("zarr store records no control rate; pass --fs"),
      std::string::npos);
  LoadOptions inspect;
  inspect.require_rate = false;
  EXPECT_EQ(read_zarr(root, inspect).episodes[0].fs, 0.0);
  LoadOptions given;
  given.fs = 10;
  EXPECT_EQ(read_zarr(root, given).episodes[2].fs, 10.0);
  write_file_atomic(root + "/.zattrs", "{\"fs\": ");
  EXPECT_NE(error_of([&] { read_zarr(root, given); }).find("invalid JSON"), std::string::npos);
}

TEST(ZarrDatasetTest, BadEpisodeEndsAreErrors) {
  testing::ScratchDir dir;
  LoadOptions options;
  options.fs = 10;
  std::string root = write_replay_buffer(dir.file("rb.zarr"));
  SyntheticArray ends{{3}, {3}, "<i8", ""};
  write_array(root + "/meta/episode_ends", ends, {4, 7, 11});
  EXPECT_NE(error_of([&] { read_zarr(root, options); }).find("last episode ends at step 11"),
            std::string::npos);
  write_array(root + "/meta/episode_ends", ends, {4, 4, 12});
  EXPECT_NE(error_of([&] { read_zarr(root, options); }).find("strictly increasing"),
            std::string::npos);
  SyntheticArray float_ends{{3}, {3}, "<f8", ""};
  write_array(root + "/meta/episode_ends", float_ends, {4, 7, 12});
  EXPECT_NE(error_of([&] { read_zarr(root, options); }).find("float type"), std::string::npos);
  write_array(root + "/meta/episode_ends", ends, {4, 7, 12});
  options.episodes = EpisodeSelection::parse("1-3");
  EXPECT_NE(error_of([&] { read_zarr(root, options); }).find("only 3 exist"), std::string::npos);
  fs::remove_all(root + "/meta");
  EXPECT_NE(error_of([&] { read_zarr(root, options); }).find("episode_ends"), std::string::npos);
}

// ---- PushT (shared data) --------------------------------------------------------------------

TEST(ZarrDatasetTest, ReadsPushT) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  const std::string root = testing::shared_data("pusht-zarr/pusht_cchi_v7_replay.zarr");
  LoadOptions options;
  options.fs = 10;
  Dataset ds = read_zarr(root, options);
  ASSERT_EQ(ds.episodes.size(), 206u);
  EXPECT_EQ(ds.num_frames(), 25650);
  EXPECT_EQ(ds.action_dim(), 2);
  ds.validate();
  const Episode& first = ds.episodes.front();
  for (const auto& [name, stream] : first.observations) {
    std::printf("PushT observation '%s': width %lld\n", name.c_str(),
                static_cast<long long>(stream.cols));
  }
  ASSERT_EQ(first.observations.size(), 3u);
  EXPECT_EQ(first.observations.at("state").cols, 5);
  EXPECT_EQ(first.observations.at("keypoint").cols, 18);
  EXPECT_EQ(first.observations.at("n_contacts").cols, 1);
  float lo = 1e9f, hi = -1e9f;
  for (const Episode& e : ds.episodes) {
    EXPECT_EQ(e.fs, 10.0);
    for (float v : e.actions.values) {
      ASSERT_TRUE(std::isfinite(v));
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
    for (float v : e.observations.at("state").values) ASSERT_TRUE(std::isfinite(v));
  }
  std::printf("PushT actions in [%.2f, %.2f]; episode 0 has %lld steps\n", lo, hi,
              static_cast<long long>(first.num_frames()));
  EXPECT_GE(lo, 0.0f);
  EXPECT_LE(hi, 520.0f);
  EXPECT_GT(hi - lo, 200.0f);

  options.episodes = EpisodeSelection::parse("0-9,200");
  Dataset sel = read_zarr(root, options);
  ASSERT_EQ(sel.episodes.size(), 11u);
  EXPECT_EQ(sel.episodes.back().index, 200);
  EXPECT_EQ(sel.episodes.back().actions.values, ds.episodes[200].actions.values);
  EXPECT_EQ(sel.episodes.back().observations.at("keypoint").values,
            ds.episodes[200].observations.at("keypoint").values);
  options.episodes = EpisodeSelection::parse("206");
  EXPECT_NE(error_of([&] { read_zarr(root, options); }).find("only 206 exist"), std::string::npos);
  EXPECT_NE(error_of([&] { read_zarr(root, {}); }).find("pass --fs"), std::string::npos);
}

}  // namespace
}  // namespace trajcat::data
