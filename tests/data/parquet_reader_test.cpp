// ParquetFile: exact values of a real LeRobot file (vs EXPECTED.json) and round trips of every
// supported encoding / codec / page version / column shape through the test writer.

#include "trajcat/data/parquet.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/parquet_test_writer.h"
#include "support/test_support.h"
#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

using testing::error_of;

using testing::TestColumn;
using testing::TestShape;
using testing::TestWriteOptions;

const char* kG1Episode0 = "lerobot-g1-pick-bottle/data/chunk-000/episode_000000.parquet";

nlohmann::json expected_g1() {
  std::ifstream in(testing::shared_data("lerobot-g1-pick-bottle/EXPECTED.json"));
  return nlohmann::json::parse(in);
}

void expect_row_exact(const Array2f& a, int64_t row, const nlohmann::json& expected) {
  ASSERT_EQ(static_cast<int64_t>(expected.size()), a.cols);
  for (int64_t c = 0; c < a.cols; ++c) {
    EXPECT_EQ(a.at(row, c), expected[static_cast<size_t>(c)].get<float>())
        << "row " << row << " col " << c;
  }
}

TEST(ParquetReaderTest, G1EpisodeMatchesExpectedValues) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  nlohmann::json ex = expected_g1()["episode_000000"];
  ParquetFile f =
      ParquetFile::open(testing::shared_data(kG1Episode0), ParquetBackendKind::kTrajcat);
  ASSERT_EQ(f.num_rows(), 479);
  EXPECT_EQ(f.column("action").path, "action.list.element");
  EXPECT_TRUE(f.column("observation.state").is_list);

  Array2f action = f.read_float_list_column("action");
  ASSERT_EQ(action.rows, ex["num_frames"].get<int64_t>());
  ASSERT_EQ(action.cols, 26);
  expect_row_exact(action, 0, ex["action_row0"]);
  expect_row_exact(action, 1, ex["action_row1"]);
  expect_row_exact(action, action.rows - 1, ex["action_last_row"]);
  for (int64_t c = 0; c < 26; ++c) {
    double sum = 0;
    for (int64_t r = 0; r < action.rows; ++r) sum += action.at(r, c);
    double want = ex["action_column_sums_float64"][static_cast<size_t>(c)].get<double>();
    EXPECT_NEAR(sum, want, 1e-9 * std::abs(want)) << "column " << c;
  }

  Array2f state = f.read_float_list_column("observation.state");
  ASSERT_EQ(state.rows, 479);
  expect_row_exact(state, 0, ex["observation_state_row0"]);

  std::vector<double> ts = f.read_double_column("timestamp");
  ASSERT_EQ(ts.size(), 479u);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_EQ(static_cast<float>(ts[i]), ex["timestamp_first3"][i].get<float>());
  }
  std::vector<int64_t> frames = f.read_int64_column("frame_index");
  for (int64_t t = 0; t < 479; ++t) ASSERT_EQ(frames[static_cast<size_t>(t)], t);
  for (int64_t e : f.read_int64_column("episode_index")) ASSERT_EQ(e, 0);
}

TEST(ParquetReaderTest, G1FileWrongRequestsAreClearErrors) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  ParquetFile f =
      ParquetFile::open(testing::shared_data(kG1Episode0), ParquetBackendKind::kTrajcat);
  std::string e = error_of([&] { f.read_float_list_column("nope"); });
  EXPECT_NE(e.find("no column 'nope'"), std::string::npos) << e;
  EXPECT_NE(e.find("observation.state"), std::string::npos) << e;
  e = error_of([&] { f.read_int64_column("timestamp"); });
  EXPECT_NE(e.find("has type FLOAT, expected INT32 or INT64"), std::string::npos) << e;
  e = error_of([&] { f.read_int64_column("action"); });
  EXPECT_NE(e.find("is a list"), std::string::npos) << e;
  e = error_of([&] { f.read_float_list_column("frame_index"); });
  EXPECT_NE(e.find("is not a list"), std::string::npos) << e;
}

// A table with every supported column kind, 50 rows.
struct Table {
  int64_t rows = 50;
  std::vector<TestColumn> columns;
};

Table make_table(bool dictionary) {
  Table t;
  const int64_t n = t.rows;
  std::vector<int64_t> ids, small;
  std::vector<double> reals, floats, list;
  std::vector<std::string> names;
  std::vector<std::vector<std::string>> tags;
  for (int64_t r = 0; r < n; ++r) {
    ids.push_back(r * 1000003 - 7);
    small.push_back(r % 3);  // long runs for the dictionary indices
    reals.push_back(std::sin(static_cast<double>(r)) * 1e6);
    floats.push_back(static_cast<float>(r) / 7.0f);
    for (int k = 0; k < 4; ++k) list.push_back(static_cast<float>(r * 4 + k) * 0.25f - 3.0f);
    names.push_back(r % 5 == 0 ? "" : "name-" + std::to_string(r % 4));
    std::vector<std::string> row;
    for (int64_t k = 0; k < r % 3; ++k) row.push_back("tag" + std::to_string((r + k) % 4));
    tags.push_back(row);
  }
  t.columns.push_back(testing::int64_column("id", ids, dictionary));
  t.columns.back().shape = TestShape::kRequired;
  t.columns.push_back(testing::int64_column("small", small, dictionary));
  t.columns.push_back(testing::double_column("real", reals, dictionary));
  t.columns.push_back(testing::float_column("float", floats, dictionary));
  t.columns.push_back(testing::float_list_column("observation.state", list, 4, dictionary));
  t.columns.push_back(testing::string_column("name", names, dictionary));
  t.columns.push_back(testing::string_list_column("tags", tags, dictionary));
  TestColumn i32;
  i32.name = "i32";
  i32.type = 1;
  for (int64_t r = 0; r < n; ++r) i32.ints.push_back(-r * 77);
  i32.dictionary = dictionary;
  t.columns.push_back(i32);
  TestColumn flba;
  flba.name = "fixed";
  flba.type = 7;
  flba.type_length = 3;
  for (int64_t r = 0; r < n; ++r)
    flba.bytes.push_back(std::string("ab") + static_cast<char>('a' + r % 26));
  flba.dictionary = dictionary;
  t.columns.push_back(flba);
  TestColumn flags;
  flags.name = "flag";
  flags.type = 0;
  for (int64_t r = 0; r < n; ++r) flags.ints.push_back(r % 3 == 0 || r > 40);
  t.columns.push_back(flags);  // booleans are never dictionary-encoded
  return t;
}

void expect_table(const ParquetFile& f, const Table& t) {
  ASSERT_EQ(f.num_rows(), t.rows);
  EXPECT_EQ(f.read_int64_column("id"), t.columns[0].ints);
  EXPECT_EQ(f.read_int64_column("small"), t.columns[1].ints);
  EXPECT_EQ(f.read_double_column("real"), t.columns[2].reals);
  EXPECT_EQ(f.read_double_column("float"), t.columns[3].reals);
  Array2f list = f.read_float_list_column("observation.state");
  ASSERT_EQ(list.rows, t.rows);
  ASSERT_EQ(list.cols, 4);
  for (size_t i = 0; i < list.values.size(); ++i) {
    ASSERT_EQ(list.values[i], static_cast<float>(t.columns[4].reals[i])) << i;
  }
  EXPECT_EQ(f.read_string_column("name"), t.columns[5].bytes);
  std::vector<std::vector<std::string>> tags = f.read_string_list_column("tags");
  ASSERT_EQ(tags.size(), static_cast<size_t>(t.rows));
  size_t next = 0;
  for (int64_t r = 0; r < t.rows; ++r) {
    ASSERT_EQ(static_cast<int64_t>(tags[static_cast<size_t>(r)].size()), r % 3);
    for (const std::string& s : tags[static_cast<size_t>(r)])
      EXPECT_EQ(s, t.columns[6].bytes[next++]);
  }
  EXPECT_EQ(f.read_int64_column("i32"), t.columns[7].ints);
  EXPECT_EQ(f.read_double_column("i32").at(3), -231.0);
  EXPECT_EQ(f.read_string_column("fixed"), t.columns[8].bytes);
  std::vector<bool> flags = f.read_bool_column("flag");
  ASSERT_EQ(flags.size(), static_cast<size_t>(t.rows));
  for (int64_t r = 0; r < t.rows; ++r)
    EXPECT_EQ(flags[static_cast<size_t>(r)], t.columns[9].ints[static_cast<size_t>(r)] != 0);
}

struct RoundTrip {
  int32_t codec;
  bool v2;
  bool dictionary;
  int64_t rows_per_page;
  int64_t rows_per_row_group;
};

class ParquetRoundTripTest : public ::testing::TestWithParam<RoundTrip> {};

TEST_P(ParquetRoundTripTest, DecodesWhatWasWritten) {
  const RoundTrip p = GetParam();
  Table t = make_table(p.dictionary);
  TestWriteOptions o;
  o.codec = p.codec;
  o.data_page_v2 = p.v2;
  o.rows_per_page = p.rows_per_page;
  o.rows_per_row_group = p.rows_per_row_group;
  ParquetFile f =
      ParquetFile::from_buffer(testing::write_test_parquet(t.columns, t.rows, o), "t.parquet");
  EXPECT_EQ(f.num_row_groups(),
            p.rows_per_row_group ? (t.rows + p.rows_per_row_group - 1) / p.rows_per_row_group : 1);
  expect_table(f, t);
}

std::vector<RoundTrip> round_trips() {
  std::vector<RoundTrip> out;
  for (int32_t codec : {0, 1, 2, 6}) {
    for (bool v2 : {false, true}) {
      for (bool dict : {false, true}) {
        out.push_back({codec, v2, dict, 0, 0});
        out.push_back({codec, v2, dict, 7, 23});
      }
    }
  }
  return out;
}

std::string round_trip_name(const ::testing::TestParamInfo<RoundTrip>& info) {
  const char* codec = info.param.codec == 0   ? "plain"
                      : info.param.codec == 1 ? "snappy"
                      : info.param.codec == 2 ? "gzip"
                                              : "zstd";
  return std::string(codec) + (info.param.v2 ? "_v2" : "_v1") +
         (info.param.dictionary ? "_dict" : "_plainenc") +
         (info.param.rows_per_page ? "_paged" : "_onepage");
}

INSTANTIATE_TEST_SUITE_P(AllEncodings, ParquetRoundTripTest, ::testing::ValuesIn(round_trips()),
                         round_trip_name);

TEST(ParquetReaderTest, WrittenFileOpensFromDisk) {
  testing::ScratchDir dir;
  Table t = make_table(true);
  testing::write_test_parquet_file(dir.file("x.parquet"), t.columns, t.rows, {1, -1, false, 10, 0});
  expect_table(ParquetFile::open(dir.file("x.parquet"), ParquetBackendKind::kTrajcat), t);
  expect_table(ParquetFile::open(dir.file("x.parquet")), t);  // default backend
}

TEST(ParquetReaderTest, EmptyFileHasNoRows) {
  std::vector<TestColumn> cols{testing::int64_column("a", {}),
                               testing::float_list_column("b", {}, 2)};
  ParquetFile f = ParquetFile::from_buffer(testing::write_test_parquet(cols, 0), "empty.parquet");
  EXPECT_EQ(f.num_rows(), 0);
  EXPECT_TRUE(f.read_int64_column("a").empty());
  EXPECT_EQ(f.read_float_list_column("b").rows, 0);
}

TEST(ParquetReaderTest, NullsAreErrorsNamingTheRow) {
  TestColumn c = testing::double_column("x", {1.0, 2.0, 4.0});
  c.nulls = {false, false, true, false};
  for (bool v2 : {false, true}) {
    TestWriteOptions o;
    o.data_page_v2 = v2;
    ParquetFile f =
        ParquetFile::from_buffer(testing::write_test_parquet({c}, 4, o), "nulls.parquet");
    std::string e = error_of([&] { f.read_double_column("x"); });
    EXPECT_NE(e.find("'nulls.parquet': column 'x': row 2 is null"), std::string::npos) << e;
  }
}

TEST(ParquetReaderTest, NullOrRaggedListRowsAreErrors) {
  TestColumn c = testing::float_list_column("action", {1, 2, 3, 4, 5}, 1);
  c.list_lengths = {2, -1, 3};
  ParquetFile f = ParquetFile::from_buffer(testing::write_test_parquet({c}, 3), "l.parquet");
  std::string e = error_of([&] { f.read_float_list_column("action"); });
  EXPECT_NE(e.find("column 'action': row 1 is null"), std::string::npos) << e;

  c.list_lengths = {2, 0, 3};
  f = ParquetFile::from_buffer(testing::write_test_parquet({c}, 3), "l.parquet");
  e = error_of([&] { f.read_float_list_column("action"); });
  EXPECT_NE(e.find("row 1 has 0 elements, row 0 has 2"), std::string::npos) << e;
}

TEST(ParquetReaderTest, UnsupportedCodecIsNamed) {
  std::vector<TestColumn> cols{testing::int64_column("frame_index", {1, 2, 3})};
  for (auto [id, name] :
       {std::pair<int, const char*>{4, "BROTLI"}, {5, "LZ4"}, {7, "LZ4_RAW"}, {3, "LZO"}}) {
    TestWriteOptions o;
    o.codec_override = id;
    ParquetFile f = ParquetFile::from_buffer(testing::write_test_parquet(cols, 3, o), "c.parquet");
    std::string e = error_of([&] { f.read_int64_column("frame_index"); });
    EXPECT_NE(e.find("'c.parquet': column 'frame_index': compression codec " + std::string(name) +
                     " is not supported"),
              std::string::npos)
        << e;
  }
}

TEST(ParquetReaderTest, UnsupportedEncodingIsNamed) {
  TestColumn c = testing::int64_column("episode_index", {1, 2, 3});
  c.encoding_override = 5;  // DELTA_BINARY_PACKED
  ParquetFile f = ParquetFile::from_buffer(testing::write_test_parquet({c}, 3), "d.parquet");
  std::string e = error_of([&] { f.read_int64_column("episode_index"); });
  EXPECT_NE(e.find("column 'episode_index'"), std::string::npos) << e;
  EXPECT_NE(e.find("DELTA_BINARY_PACKED values: encoding is not supported"), std::string::npos)
      << e;
  c.encoding_override = 9;  // BYTE_STREAM_SPLIT
  f = ParquetFile::from_buffer(testing::write_test_parquet({c}, 3), "d.parquet");
  e = error_of([&] { f.read_int64_column("episode_index"); });
  EXPECT_NE(e.find("BYTE_STREAM_SPLIT"), std::string::npos) << e;
}

TEST(ParquetReaderTest, UnsupportedTypeIsNamedAndOtherColumnsStillRead) {
  TestColumn legacy;
  legacy.name = "stamp";
  legacy.type = 3;  // INT96
  legacy.bytes = {std::string(12, 'x'), std::string(12, 'y')};
  std::vector<TestColumn> cols{legacy, testing::int64_column("a", {7, 8})};
  ParquetFile f = ParquetFile::from_buffer(testing::write_test_parquet(cols, 2), "t.parquet");
  std::string e = error_of([&] { f.read_string_column("stamp"); });
  EXPECT_NE(e.find("'t.parquet'"), std::string::npos) << e;
  EXPECT_NE(e.find("INT96"), std::string::npos) << e;
  EXPECT_EQ(f.read_int64_column("a"), (std::vector<int64_t>{7, 8}));
}

TEST(ParquetReaderTest, NotParquetIsAnError) {
  std::string e = error_of([] { ParquetFile::from_buffer({'h', 'e', 'l', 'l', 'o'}, "x.txt"); });
  EXPECT_NE(e.find("'x.txt': not a parquet file"), std::string::npos) << e;
  e = error_of([] { ParquetFile::open("/nonexistent/file.parquet"); });
  EXPECT_NE(e.find("/nonexistent/file.parquet"), std::string::npos) << e;
}

TEST(ParquetReaderTest, ArrowBackendAvailabilityIsReported) {
  if (arrow_parquet_available()) GTEST_SKIP() << "built with Arrow parquet";
  std::string e = error_of([] { ParquetFile::open("x.parquet", ParquetBackendKind::kArrow); });
  EXPECT_NE(e.find("without Arrow parquet"), std::string::npos) << e;
}

}  // namespace
}  // namespace trajcat::data
