#include "trajcat/data/csv_dataset.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <functional>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

namespace trajcat::data {
namespace {

using trajcat::testing::ScratchDir;

class CsvDatasetTest : public ::testing::Test {
 protected:
  std::string write(const std::string& text, const std::string& name = "demo.csv") {
    std::string path = dir_.file(name);
    write_file_atomic(path, text);
    return path;
  }

  /// The trajcat::Error message of read_csv, or "<no error>".
  std::string error_of(const std::string& text, const LoadOptions& options = {}) {
    path_ = write(text, "bad.csv");
    try {
      read_csv(path_, options);
    } catch (const Error& e) {
      return e.what();
    }
    return "<no error>";
  }

  static LoadOptions with_fs(double fs) {
    LoadOptions o;
    o.fs = fs;
    return o;
  }

  ScratchDir dir_;
  std::string path_;  ///< file of the last error_of call
};

#define EXPECT_CONTAINS(haystack, needle) \
  EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)

TEST_F(CsvDatasetTest, ParsesEpisodesActionsAndObservations) {
  std::string path = write(
      "episode,time,action_1,action_0,obs.pos_1,obs.pos_0,obs.grip.width,task\n"
      "7,0.00,1,10,100,1000,0.5,pick cube\n"
      "7,0.05,2,20,200,2000,0.6,pick cube\n"
      "7,0.10,3,30,300,3000,0.7,pick cube\n"
      "9,1.00,4,40,400,4000,0.8,place cube\n"
      "9,1.05,5,50,500,5000,0.9,place cube\n");
  Dataset ds = read_csv(path, {});
  EXPECT_EQ(ds.format, "csv");
  ASSERT_EQ(ds.episodes.size(), 2u);
  const Episode& a = ds.episodes[0];
  const Episode& b = ds.episodes[1];
  EXPECT_EQ(a.num_frames(), 3);
  EXPECT_EQ(b.num_frames(), 2);
  EXPECT_EQ(a.action_dim(), 2);
  EXPECT_EQ(a.actions.values, (std::vector<float>{10, 1, 20, 2, 30, 3}));
  EXPECT_EQ(b.actions.values, (std::vector<float>{40, 4, 50, 5}));
  EXPECT_TRUE(a.action_names.empty());
  EXPECT_EQ(a.observations.at("pos").values, (std::vector<float>{1000, 100, 2000, 200, 3000, 300}));
  EXPECT_EQ(a.observations.at("grip").cols, 1);
  EXPECT_EQ(b.observations.at("grip").values, (std::vector<float>{0.8f, 0.9f}));
  EXPECT_EQ(a.fs, 20.0);
  EXPECT_EQ(b.fs, 20.0);
  EXPECT_EQ(a.task, "pick cube");
  EXPECT_EQ(b.task, "place cube");
  EXPECT_EQ(a.index, 0);
  EXPECT_EQ(b.index, 1);
  EXPECT_EQ(a.metadata.at("episode"), "7");
  EXPECT_EQ(b.source, path);
  EXPECT_NO_THROW(ds.validate());

  LoadOptions second;
  second.episodes = EpisodeSelection::parse("1");
  second.load_observations = false;
  Dataset only = read_csv(path, second);
  ASSERT_EQ(only.episodes.size(), 1u);
  EXPECT_EQ(only.episodes[0].index, 1);
  EXPECT_TRUE(only.episodes[0].observations.empty());
  second.episodes = EpisodeSelection::parse("2");
  EXPECT_THROW(read_csv(path, second), Error);
}

TEST_F(CsvDatasetTest, NamedActionColumnsAndQuotedHeader) {
  std::string path = write(
      "\xEF\xBB\xBF\"action.x\", \"action.grip, left\",\"obs.say \"\"hi\"\"\"\r\n"
      "1.5, -2e-3, 7\r\n"
      "\r\n"
      "+2.5,4,8\r\n");
  Dataset ds = read_csv(path, with_fs(10));
  ASSERT_EQ(ds.episodes.size(), 1u);
  const Episode& e = ds.episodes[0];
  EXPECT_EQ(e.action_names, (std::vector<std::string>{"x", "grip, left"}));
  EXPECT_EQ(e.actions.values, (std::vector<float>{1.5f, -2e-3f, 2.5f, 4.0f}));
  EXPECT_EQ(e.observations.at("say \"hi\"").values, (std::vector<float>{7, 8}));
  EXPECT_EQ(e.fs, 10.0);
}

TEST_F(CsvDatasetTest, WithoutActionColumnsEveryNumericColumnIsAnAction) {
  std::string path = write(
      "label,joint_a,joint_b,obs.state_0\n"
      "start,0.1,0.2,5\n"
      "go,0.3,0.4,6\n");
  Dataset ds = read_csv(path, with_fs(50));
  const Episode& e = ds.episodes[0];
  EXPECT_EQ(e.action_names, (std::vector<std::string>{"joint_a", "joint_b"}));
  EXPECT_EQ(e.actions.values, (std::vector<float>{0.1f, 0.2f, 0.3f, 0.4f}));
  EXPECT_EQ(e.observations.at("state").values, (std::vector<float>{5, 6}));
  EXPECT_EQ(e.metadata.at("ignored_columns"), "label");

  LoadOptions key = with_fs(50);
  key.action_key = "joint_a";
  EXPECT_EQ(read_csv(path, key).episodes[0].action_dim(), 1);
  key.action_key = "target";
  EXPECT_CONTAINS(error_of("a,b\n1,2\n", key), "no action column 'target'");
}

TEST_F(CsvDatasetTest, RateFromTimeColumn) {
  std::string text = "timestamp,action_0\n";
  for (int i = 0; i < 40; ++i) text += fmt::format("{:.6f},{}\n", 2.0 + i / 30.0, i);
  std::string path = write(text);
  EXPECT_EQ(read_csv(path, {}).episodes[0].fs, 30.0);             // 1/0.033333 snapped to 30
  EXPECT_EQ(read_csv(path, with_fs(30.1)).episodes[0].fs, 30.1);  // given rate within 1%

  std::string ntsc = "time,action_0\n";
  for (int i = 0; i < 10; ++i) ntsc += fmt::format("{:.9f},{}\n", i / 29.97, i);
  EXPECT_NEAR(read_csv(write(ntsc, "ntsc.csv"), {}).episodes[0].fs, 29.97, 1e-6);

  EXPECT_CONTAINS(error_of(text, with_fs(20)),
                  "episode 0: the time column gives 30 Hz but 20 Hz was given (--fs)");

  // A single-row episode takes the rate of the others.
  Dataset ds = read_csv(write("episode,time,action_0\n0,0,1\n0,0.1,2\n1,5,3\n", "one.csv"), {});
  EXPECT_EQ(ds.episodes[1].fs, 10.0);
  EXPECT_EQ(ds.episodes[1].num_frames(), 1);
}

TEST_F(CsvDatasetTest, RateErrors) {
  // Uneven steps are an irregular log: it loads with its timestamps at the mean rate.
  std::string uneven = "time,action_0\n0,1\n0.1,2\n0.2,3\n0.35,4\n0.45,5\n";
  const Episode irregular = read_csv(write(uneven, "uneven.csv"), {}).episodes[0];
  EXPECT_EQ(irregular.timestamps, (std::vector<double>{0, 0.1, 0.2, 0.35, 0.45}));
  EXPECT_NEAR(irregular.fs, 4 / 0.45, 1e-12);

  std::string message = error_of("time,action_0\n0,1\n0.1,2\n0.1,3\n");
  EXPECT_CONTAINS(message, "line 4 column 1 ('time'): time 0.1 does not increase");

  message = error_of("action_0\n1\n2\n");
  EXPECT_CONTAINS(message, "'" + path_ + "' records no rate");
  EXPECT_CONTAINS(message, "--fs");
  LoadOptions inspect;
  inspect.require_rate = false;
  EXPECT_EQ(read_csv(write("action_0\n1\n2\n"), inspect).episodes[0].fs, 0.0);
  EXPECT_EQ(read_csv(write("action_0\n1\n2\n"), with_fs(15)).episodes[0].fs, 15.0);
}

TEST_F(CsvDatasetTest, ErrorsNameFileLineAndColumn) {
  LoadOptions o = with_fs(10);
  EXPECT_CONTAINS(error_of("", o), "empty file");
  EXPECT_CONTAINS(error_of("\n  \n\n", o), "empty file");
  EXPECT_CONTAINS(error_of("action_0,action_1\n", o), "only a header row, no data rows");

  std::string message = error_of("action_0,action_1\n1,2\n3\n", o);
  EXPECT_EQ(message, "'" + path_ + "' line 3: 1 fields, but the header (line 1) has 2 columns");

  message = error_of("action_0,action_1\n1,2\n3,abc\n", o);
  EXPECT_EQ(message, "'" + path_ + "' line 3 column 2 ('action_1'): 'abc' is not a number");
  message = error_of("action_0,action_1\n1,\n", o);
  EXPECT_EQ(message, "'" + path_ + "' line 2 column 2 ('action_1'): empty cell, expected a number");
  message = error_of("a,b\n1,2\n3,x\n", o);  // numeric fallback columns are checked too
  EXPECT_CONTAINS(message, "line 3 column 2 ('b'): 'x' is not a number");
  message = error_of("action_0,obs.p_0\n1,2\n3,4y\n", o);
  EXPECT_CONTAINS(message, "line 3 column 2 ('obs.p_0'): '4y' is not a number");

  EXPECT_CONTAINS(error_of("\"action_0,x\n1\n", o), "line 1 column 1: quoted field opened");
  EXPECT_CONTAINS(error_of("\"a\"b,c\n1,2\n", o), "unexpected text after a quoted field");
  EXPECT_CONTAINS(error_of("action_0,,x\n1,2,3\n", o), "line 1 column 2: empty column name");
  EXPECT_CONTAINS(error_of("x,action_0,x\n1,2,3\n", o),
                  "line 1 column 3: duplicate column name 'x' (also column 1)");
  EXPECT_CONTAINS(error_of("action_0,action_2\n1,2\n", o),
                  "column action_1 is missing (found action_2 at column 2)");
  EXPECT_CONTAINS(error_of("action_0,action.y\n1,2\n", o),
                  "columns mix action_<i> and action.<name> forms");
  EXPECT_CONTAINS(error_of("action_0,obs.p_0,obs.p.x\n1,2,3\n", o),
                  "columns mix obs.p_<i> and obs.p.<name> forms");
  EXPECT_CONTAINS(error_of("label\nfoo\n", o), "no action columns");

  message = error_of("episode,action_0\n0,1\n1,2\n0,3\n", o);
  EXPECT_CONTAINS(message, "line 4 column 1 ('episode'): episode '0' resumes after");
  message = error_of("episode,action_0\n0,1\n,2\n", o);
  EXPECT_CONTAINS(message, "line 3 column 1 ('episode'): empty episode value");
  message = error_of("", with_fs(10));
  EXPECT_CONTAINS(message, "'" + path_ + "'");
}

}  // namespace
}  // namespace trajcat::data
