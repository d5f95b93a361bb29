// Corrupt Parquet input (truncations, byte flips, absurd claimed sizes) must throw
// trajcat::Error or decode to exactly the right shapes: never crash, hang or over-allocate.

#include <gtest/gtest.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>

#include "support/parquet_test_writer.h"
#include "support/test_support.h"
#include "trajcat/core/error.h"
#include "trajcat/data/parquet.h"

namespace trajcat::data {
namespace {

using testing::error_of;

std::vector<uint8_t> g1_episode0() {
  std::ifstream in(
      testing::shared_data("lerobot-g1-pick-bottle/data/chunk-000/episode_000000.parquet"),
      std::ios::binary);
  return std::vector<uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

enum class Outcome { kThrew, kTolerated };

// Opens and decodes every column the LeRobot reader uses; checks the shapes of what comes back.
Outcome attempt(std::vector<uint8_t> bytes, const std::string& what) {
  try {
    ParquetFile f = ParquetFile::from_buffer(std::move(bytes), "corrupt.parquet");
    Array2f action = f.read_float_list_column("action");
    Array2f state = f.read_float_list_column("observation.state");
    EXPECT_EQ(action.rows, 479) << what;
    EXPECT_EQ(action.cols, 26) << what;
    EXPECT_EQ(state.rows, 479) << what;
    EXPECT_EQ(state.cols, 26) << what;
    for (const char* name : {"frame_index", "episode_index", "index", "task_index"}) {
      EXPECT_EQ(f.read_int64_column(name).size(), 479u) << what << " " << name;
    }
    EXPECT_EQ(f.read_double_column("timestamp").size(), 479u) << what;
    return Outcome::kTolerated;
  } catch (const Error&) {
    return Outcome::kThrew;
  }
}

struct Counts {
  int threw = 0;
  int tolerated = 0;
  void add(Outcome o) { (o == Outcome::kThrew ? threw : tolerated)++; }
};

TEST(ParquetCorruptionTest, TruncationsThrow) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  const std::vector<uint8_t> file = g1_episode0();
  ASSERT_GT(file.size(), 10000u);
  std::vector<size_t> lengths;
  for (size_t n = 0; n < file.size(); n += 997) lengths.push_back(n);
  for (size_t k = 1; k <= 64; ++k) lengths.push_back(file.size() - k);
  uint32_t footer;
  std::memcpy(&footer, file.data() + file.size() - 8, 4);
  const size_t footer_start = file.size() - 8 - footer;
  for (size_t k = 0; k < 16; ++k) lengths.push_back(footer_start + k);
  Counts counts;
  for (size_t n : lengths) {
    Outcome o = attempt(std::vector<uint8_t>(file.begin(), file.begin() + static_cast<long>(n)),
                        "truncated to " + std::to_string(n));
    EXPECT_EQ(o, Outcome::kThrew) << "truncated to " << n << " bytes";
    counts.add(o);
  }
  std::printf("[ truncation ] %zu lengths: %d threw trajcat::Error, %d tolerated\n", lengths.size(),
              counts.threw, counts.tolerated);
}

TEST(ParquetCorruptionTest, ByteFlipsThrowOrKeepShapes) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  const std::vector<uint8_t> file = g1_episode0();
  uint32_t footer;
  std::memcpy(&footer, file.data() + file.size() - 8, 4);
  const size_t footer_start = file.size() - 8 - footer;
  std::mt19937 rng(20240607);
  auto start = std::chrono::steady_clock::now();
  Counts whole, in_footer;
  for (int i = 0; i < 1000; ++i) {
    // Half the flips land in the footer, where the structure (sizes, offsets, types) lives.
    bool footer_flip = i % 2 == 1;
    size_t lo = footer_flip ? footer_start : 0;
    size_t pos = lo + rng() % (file.size() - lo);
    std::vector<uint8_t> bytes = file;
    uint8_t flip = (i % 3 == 0) ? static_cast<uint8_t>(1u << (rng() % 8))
                                : static_cast<uint8_t>(1 + rng() % 255);
    bytes[pos] ^= flip;
    Outcome o = attempt(std::move(bytes), "flip at " + std::to_string(pos));
    (footer_flip ? in_footer : whole).add(o);
  }
  double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "[ byte flips ] anywhere: %d threw, %d tolerated; footer: %d threw, %d tolerated (%.2f s)\n",
      whole.threw, whole.tolerated, in_footer.threw, in_footer.tolerated, seconds);
}

void put_u32(std::vector<uint8_t>* bytes, size_t pos, uint32_t v) {
  std::memcpy(bytes->data() + pos, &v, 4);
}

TEST(ParquetCorruptionTest, AbsurdFooterLengthThrows) {
  std::vector<testing::TestColumn> cols{testing::int64_column("a", {1, 2, 3})};
  std::vector<uint8_t> bytes = testing::write_test_parquet(cols, 3);
  for (uint32_t bad : {0u, 0x7fffffffu, 0xffffffffu, static_cast<uint32_t>(bytes.size())}) {
    std::vector<uint8_t> b = bytes;
    put_u32(&b, b.size() - 8, bad);
    EXPECT_EQ(attempt(b, "footer length"), Outcome::kThrew);
    EXPECT_THROW(ParquetFile::from_buffer(b, "f.parquet"), Error) << bad;
  }
}

TEST(ParquetCorruptionTest, HugePageSizeThrowsWithoutAllocating) {
  std::vector<int64_t> values(100);
  for (size_t i = 0; i < values.size(); ++i) values[i] = static_cast<int64_t>(i);
  std::vector<uint8_t> good =
      testing::write_test_parquet({testing::int64_column("a", values)}, 100);
  // The first page header follows "PAR1": 0x15 type (i32 field 1), its value, then 0x15 and the
  // uncompressed_page_size varint. Replace that varint with 2^31 - 1 (zigzag-encoded).
  ASSERT_EQ(good[4], 0x15);
  ASSERT_EQ(good[6], 0x15);
  std::vector<uint8_t> bad(good.begin(), good.begin() + 7);
  size_t old_end = 7;
  while (good[old_end] & 0x80) ++old_end;
  uint64_t v = uint64_t{0x7fffffff} * 2;
  while (v >= 0x80) {
    bad.push_back(static_cast<uint8_t>((v & 0x7f) | 0x80));
    v >>= 7;
  }
  bad.push_back(static_cast<uint8_t>(v));
  bad.insert(bad.end(), good.begin() + static_cast<long>(old_end) + 1, good.end());
  std::string e =
      error_of([&] { ParquetFile::from_buffer(bad, "h.parquet").read_int64_column("a"); });
  EXPECT_NE(e.find("'h.parquet': column 'a': page at byte 4: claims 2147483647 uncompressed bytes"),
            std::string::npos)
      << e;
}

TEST(ParquetCorruptionTest, HugeClaimedRowCountsThrowWithoutAllocating) {
  testing::TestColumn c = testing::int64_column("a", std::vector<int64_t>(8, 5), true);
  testing::TestWriteOptions o;
  o.claimed_rows = int64_t{1} << 40;
  std::vector<uint8_t> bytes = testing::write_test_parquet({c}, 8, o);
  ParquetFile f = ParquetFile::from_buffer(bytes, "rows.parquet");
  EXPECT_EQ(f.num_rows(), int64_t{1} << 40);
  std::string e = error_of([&] { f.read_int64_column("a"); });
  EXPECT_NE(e.find("column chunk claims 1099511627776 values in"), std::string::npos) << e;
  // A claim the bytes could hold but the pages do not: the pages run out first.
  o.claimed_rows = 9;
  e = error_of([&] {
    ParquetFile::from_buffer(testing::write_test_parquet({c}, 8, o), "r.parquet")
        .read_int64_column("a");
  });
  EXPECT_NE(e.find("column chunk ends after 8 of its 9 values"), std::string::npos) << e;
}

// Files from the test writer, uncompressed so flips hit levels, RLE runs, dictionary indices
// and page headers directly; v1 and v2 pages, plain and dictionary encodings.
TEST(ParquetCorruptionTest, WrittenFilesThrowOrKeepShapesUnderFlips) {
  const int64_t rows = 40;
  std::vector<int64_t> ids, small;
  std::vector<double> list;
  std::vector<std::vector<std::string>> tags;
  for (int64_t r = 0; r < rows; ++r) {
    ids.push_back(r * 31);
    small.push_back(r / 9);
    for (int k = 0; k < 3; ++k) list.push_back(static_cast<double>(r % 5 + k));
    tags.push_back(
        std::vector<std::string>(static_cast<size_t>(r % 3), "t" + std::to_string(r % 2)));
  }
  std::mt19937 rng(7);
  Counts counts;
  for (int config = 0; config < 4; ++config) {
    bool dict = config % 2 == 1;
    testing::TestWriteOptions o;
    o.data_page_v2 = config >= 2;
    o.rows_per_page = 9;
    o.rows_per_row_group = 25;
    std::vector<testing::TestColumn> cols{testing::int64_column("id", ids, dict),
                                          testing::int64_column("small", small, dict),
                                          testing::float_list_column("action", list, 3, dict),
                                          testing::string_list_column("tags", tags, dict)};
    const std::vector<uint8_t> good = testing::write_test_parquet(cols, rows, o);
    auto check = [&](std::vector<uint8_t> bytes, const std::string& what) {
      try {
        ParquetFile f = ParquetFile::from_buffer(std::move(bytes), "w.parquet");
        EXPECT_EQ(f.read_int64_column("id").size(), 40u) << what;
        EXPECT_EQ(f.read_int64_column("small").size(), 40u) << what;
        Array2f a = f.read_float_list_column("action");
        EXPECT_EQ(a.rows, 40) << what;
        EXPECT_EQ(a.cols, 3) << what;
        EXPECT_EQ(f.read_string_list_column("tags").size(), 40u) << what;
        counts.add(Outcome::kTolerated);
      } catch (const Error&) {
        counts.add(Outcome::kThrew);
      }
    };
    for (size_t n = 0; n < good.size(); n += 37) {
      check(std::vector<uint8_t>(good.begin(), good.begin() + static_cast<long>(n)), "truncated");
    }
    for (int i = 0; i < 250; ++i) {
      std::vector<uint8_t> bytes = good;
      size_t pos = rng() % bytes.size();
      bytes[pos] ^= static_cast<uint8_t>(1 + rng() % 255);
      check(std::move(bytes),
            "config " + std::to_string(config) + " flip at " + std::to_string(pos));
    }
  }
  std::printf("[ written files ] truncations + 1000 flips: %d threw, %d tolerated\n", counts.threw,
              counts.tolerated);
}

}  // namespace
}  // namespace trajcat::data
