// read_lerobot: the shared G1 v2.1 dataset against EXPECTED.json, and small v2.1 / v3.0
// datasets written with the test Parquet writer.

#include "trajcat/data/lerobot.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/parquet_test_writer.h"
#include "support/test_support.h"
#include "support/video_test_writer.h"
#include "trajcat/core/error.h"
#include "trajcat/data/dataset_io.h"

namespace fs = std::filesystem;

namespace trajcat::data {
namespace {

using testing::error_of;

using testing::TestColumn;

const char* kG1 = "lerobot-g1-pick-bottle";

void write_text(const std::string& path, const std::string& text) {
  fs::create_directories(fs::path(path).parent_path());
  std::ofstream(path) << text;
}

LoadOptions select(const std::string& text) {
  LoadOptions o;
  o.episodes = EpisodeSelection::parse(text);
  return o;
}

TEST(LeRobotTest, G1DatasetMatchesExpected) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  std::ifstream in(testing::shared_data(std::string(kG1) + "/EXPECTED.json"));
  nlohmann::json ex = nlohmann::json::parse(in);
  Dataset ds = read_lerobot(testing::shared_data(kG1), {});
  EXPECT_EQ(ds.format, "lerobot-v2.1");
  ASSERT_EQ(ds.episodes.size(), 100u);
  EXPECT_EQ(ds.num_frames(), ex["total_frames"].get<int64_t>());
  EXPECT_EQ(ds.num_frames(), 35965);
  EXPECT_EQ(ds.action_dim(), 26);
  EXPECT_EQ(ds.rates(), std::vector<double>{30.0});
  for (size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(ds.episodes[i].num_frames(), ex["episode_lengths_first10"][i].get<int64_t>()) << i;
  }
  const Episode& ep = ds.episodes[0];
  EXPECT_EQ(ep.index, 0);
  EXPECT_EQ(ep.fs, 30.0);
  ASSERT_EQ(ep.action_names.size(), 26u);
  EXPECT_EQ(ep.action_names.front(), "kLeftShoulderPitch");
  EXPECT_EQ(ep.action_names.back(), "kRightHandThumbRotation");
  EXPECT_EQ(ep.task, "Pick up the yellow bottle on the table.");
  EXPECT_EQ(fs::path(ep.source).filename(), "episode_000000.parquet");
  EXPECT_EQ(ep.metadata.at("lerobot_version"), "v2.1");
  const nlohmann::json& e0 = ex["episode_000000"];
  for (int64_t c = 0; c < 26; ++c) {
    EXPECT_EQ(ep.actions.at(0, c), e0["action_row0"][static_cast<size_t>(c)].get<float>());
    EXPECT_EQ(ep.actions.at(478, c), e0["action_last_row"][static_cast<size_t>(c)].get<float>());
  }
  ASSERT_EQ(ep.observations.count("observation.state"), 1u);
  const Array2f& state = ep.observations.at("observation.state");
  ASSERT_EQ(state.rows, 479);
  ASSERT_EQ(state.cols, 26);
  for (int64_t c = 0; c < 26; ++c) {
    EXPECT_EQ(state.at(0, c), e0["observation_state_row0"][static_cast<size_t>(c)].get<float>());
  }
  for (size_t i = 0; i < ds.episodes.size(); ++i)
    EXPECT_EQ(ds.episodes[i].index, static_cast<int64_t>(i));
  ds.validate();
}

TEST(LeRobotTest, G1SelectionLoadsOnlyThoseEpisodes) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  Dataset ds = read_lerobot(testing::shared_data(kG1), select("90-99"));
  ASSERT_EQ(ds.episodes.size(), 10u);
  for (size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(ds.episodes[i].index, 90 + static_cast<int64_t>(i));
    EXPECT_EQ(fs::path(ds.episodes[i].source).filename(),
              fmt::format("episode_{:06d}.parquet", 90 + i));
  }
  std::string e = error_of([&] { read_lerobot(testing::shared_data(kG1), select("99-100")); });
  EXPECT_NE(e.find("asks for episode 100 but only 100 exist"), std::string::npos) << e;
}

TEST(LeRobotTest, G1OptionsAreHonoured) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  LoadOptions o = select("3");
  o.load_observations = false;
  Dataset ds = read_lerobot(testing::shared_data(kG1), o);
  ASSERT_EQ(ds.episodes.size(), 1u);
  EXPECT_TRUE(ds.episodes[0].observations.empty());
  EXPECT_EQ(ds.episodes[0].num_frames(), 459);

  o.fs = 30.0;
  EXPECT_EQ(read_lerobot(testing::shared_data(kG1), o).episodes.size(), 1u);
  o.fs = 50.0;
  std::string e = error_of([&] { read_lerobot(testing::shared_data(kG1), o); });
  EXPECT_NE(e.find("info.json': fps is 30 Hz but a rate of 50 Hz was requested"), std::string::npos)
      << e;

  o.fs = 0;
  o.load_observations = true;
  Dataset normal = read_lerobot(testing::shared_data(kG1), o);
  o.action_key = "observation.state";
  ds = read_lerobot(testing::shared_data(kG1), o);
  ASSERT_EQ(ds.episodes[0].num_frames(), 459);
  EXPECT_EQ(ds.episodes[0].observations.count("observation.state"), 0u);  // it is the action now
  EXPECT_EQ(ds.episodes[0].actions.values,
            normal.episodes[0].observations.at("observation.state").values);
  o.action_key = "nope";
  e = error_of([&] { read_lerobot(testing::shared_data(kG1), o); });
  EXPECT_NE(e.find("features has no 'nope'"), std::string::npos) << e;
}

// A copy of the G1 metadata with only the first two episodes' data files.
void copy_g1_subset(const std::string& to) {
  fs::path from = testing::shared_data(kG1);
  fs::create_directories(fs::path(to) / "meta");
  fs::create_directories(fs::path(to) / "data" / "chunk-000");
  for (const char* f : {"info.json", "episodes.jsonl", "tasks.jsonl"}) {
    fs::copy_file(from / "meta" / f, fs::path(to) / "meta" / f);
  }
  for (const char* f : {"episode_000000.parquet", "episode_000001.parquet"}) {
    fs::copy_file(from / "data" / "chunk-000" / f, fs::path(to) / "data" / "chunk-000" / f);
  }
}

TEST(LeRobotTest, MissingDataFileIsNamed) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  testing::ScratchDir dir;
  copy_g1_subset(dir.path());
  EXPECT_EQ(read_lerobot(dir.path(), select("0-1")).episodes.size(), 2u);
  std::string e = error_of([&] { read_lerobot(dir.path(), select("0-2")); });
  EXPECT_NE(e.find("data/chunk-000/episode_000002.parquet': missing data file"), std::string::npos)
      << e;
}

TEST(LeRobotTest, LengthMismatchIsAnError) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  testing::ScratchDir dir;
  copy_g1_subset(dir.path());
  // Swap episode 1's file for episode 0's: wrong episode_index and length.
  fs::copy_file(dir.file("data/chunk-000/episode_000000.parquet"),
                dir.file("data/chunk-000/episode_000001.parquet"),
                fs::copy_options::overwrite_existing);
  std::string e = error_of([&] { read_lerobot(dir.path(), select("1")); });
  EXPECT_NE(e.find("episode_000001.parquet': row 0 has episode_index 0, expected 1"),
            std::string::npos)
      << e;
}

// Data files are decoded on several threads (LoadOptions::threads); the episodes and the error
// reported do not depend on how many.
TEST(LeRobotTest, G1LoadsTheSameOnOneAndSeveralThreads) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  LoadOptions one;
  one.threads = 1;
  LoadOptions several;
  several.threads = 4;
  const std::string g1 = testing::shared_data(kG1);
  Dataset a = read_lerobot(g1, one);
  Dataset b = read_lerobot(g1, several);
  ASSERT_EQ(a.episodes.size(), b.episodes.size());
  for (size_t i = 0; i < a.episodes.size(); ++i) {
    EXPECT_EQ(a.episodes[i].index, b.episodes[i].index);
    EXPECT_EQ(a.episodes[i].source, b.episodes[i].source);
    EXPECT_EQ(a.episodes[i].actions.values, b.episodes[i].actions.values) << "episode " << i;
    EXPECT_EQ(a.episodes[i].observations.at("observation.state").values,
              b.episodes[i].observations.at("observation.state").values);
  }
}

TEST(LeRobotTest, FirstBadEpisodeIsReportedWhateverTheThreadCount) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  testing::ScratchDir dir;
  copy_g1_subset(dir.path());
  const fs::path from = fs::path(testing::shared_data(kG1)) / "data" / "chunk-000";
  for (const char* f : {"episode_000002.parquet", "episode_000003.parquet"}) {
    fs::copy_file(from / f, fs::path(dir.path()) / "data" / "chunk-000" / f);
  }
  // Episode 1 holds episode 0's rows and episode 3 is missing: episode 1 is the first error.
  fs::copy_file(dir.file("data/chunk-000/episode_000000.parquet"),
                dir.file("data/chunk-000/episode_000001.parquet"),
                fs::copy_options::overwrite_existing);
  fs::remove(dir.file("data/chunk-000/episode_000003.parquet"));
  for (int threads : {1, 2, 4}) {
    LoadOptions o = select("0-3");
    o.threads = threads;
    std::string e = error_of([&] { read_lerobot(dir.path(), o); });
    EXPECT_NE(e.find("episode_000001.parquet': row 0 has episode_index 0, expected 1"),
              std::string::npos)
        << threads << " threads: " << e;
  }
}

// stream_dataset hands the episodes load_dataset returns, in order, while files decode ahead;
// an error of the sink stops it (no hang, whatever the thread count).
TEST(LeRobotTest, StreamedEpisodesAreTheLoadedOnes) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  const std::string g1 = testing::shared_data(kG1);
  LoadOptions o = select("0-19");
  const Dataset loaded = load_dataset(g1, o);
  for (int threads : {1, 2, 4}) {
    o.threads = threads;
    std::vector<Episode> streamed;
    Dataset info = stream_dataset(g1, o, [&](Episode&& e) { streamed.push_back(std::move(e)); });
    EXPECT_EQ(info.format, loaded.format);
    EXPECT_TRUE(info.episodes.empty());
    ASSERT_EQ(streamed.size(), loaded.episodes.size()) << threads << " threads";
    for (size_t i = 0; i < streamed.size(); ++i) {
      EXPECT_EQ(streamed[i].index, loaded.episodes[i].index);
      EXPECT_EQ(streamed[i].actions.values, loaded.episodes[i].actions.values);
    }
    int seen = 0;
    std::string e = error_of([&] {
      stream_dataset(g1, o, [&](Episode&&) {
        if (++seen == 5) fail("sink stops at the fifth episode");
      });
    });
    EXPECT_NE(e.find("sink stops at the fifth episode"), std::string::npos) << e;
    EXPECT_EQ(seen, 5) << threads << " threads";
  }
}

TEST(LeRobotTest, MalformedInfoJsonIsNamed) {
  testing::ScratchDir dir;
  const std::string info = dir.file("meta/info.json");
  write_text(info, R"({"codebase_version": "v2.1", "fps": 30, "features": {)");
  std::string e = error_of([&] { read_lerobot(dir.path(), {}); });
  EXPECT_NE(e.find("'" + info + "': malformed JSON"), std::string::npos) << e;

  write_text(info, R"({"codebase_version": "v2.1", "fps": 0, "features": {}})");
  e = error_of([&] { read_lerobot(dir.path(), {}); });
  EXPECT_NE(e.find("'" + info + "': fps is 0, expected a positive rate"), std::string::npos) << e;

  write_text(info, R"({"codebase_version": "v1.6", "fps": 30, "features": {}})");
  e = error_of([&] { read_lerobot(dir.path(), {}); });
  EXPECT_NE(e.find("codebase_version 'v1.6' is not supported"), std::string::npos) << e;

  write_text(info, R"({"codebase_version": "v2.1", "fps": "fast", "features": {}})");
  e = error_of([&] { read_lerobot(dir.path(), {}); });
  EXPECT_NE(e.find("missing numeric field 'fps'"), std::string::npos) << e;

  write_text(
      info,
      R"({"codebase_version": "v2.1", "fps": 30, "features": {"action": {"dtype": "float32", "shape": [2], "names": ["a", "b", "c"]}}})");
  e = error_of([&] { read_lerobot(dir.path(), {}); });
  EXPECT_NE(e.find("features.action.names has 3 names, its shape says 2"), std::string::npos) << e;

  e = error_of([&] { read_lerobot(dir.file("nowhere"), {}); });
  EXPECT_NE(e.find("nowhere/meta/info.json"), std::string::npos) << e;
}

// A tiny v3.0 dataset: 3 episodes (lengths 4, 5, 3) in data files of `chunk-000`.
struct V3Dataset {
  std::vector<int64_t> lengths{4, 5, 3};
  std::vector<std::string> tasks{"stack the cups", "open the drawer"};
  std::vector<int64_t> task_of{1, 0, 1};
  /// Added to the timestamp of odd frames (seconds): 0 = regular 10 Hz timestamps.
  double jitter = 0.0;

  float action(int64_t ep, int64_t t, int64_t d) const {
    return static_cast<float>(ep * 100 + t * 10 + d) * 0.5f;
  }
  float state(int64_t ep, int64_t t, int64_t d) const { return -action(ep, t, d); }

  // Writes the data of episodes [first, last) into data/chunk-000/file-<file>.parquet.
  void write_data(const std::string& root, int file, int64_t first, int64_t last, int64_t* global,
                  testing::TestWriteOptions o) const {
    std::vector<double> act, st, ts;
    std::vector<int64_t> frame, episode, index, task;
    for (int64_t ep = first; ep < last; ++ep) {
      for (int64_t t = 0; t < lengths[static_cast<size_t>(ep)]; ++t) {
        for (int64_t d = 0; d < 2; ++d) act.push_back(action(ep, t, d));
        for (int64_t d = 0; d < 3; ++d) st.push_back(state(ep, t, d));
        ts.push_back(static_cast<float>(t) / 10.0f + static_cast<float>(t % 2 ? jitter : 0.0));
        frame.push_back(t);
        episode.push_back(ep);
        index.push_back((*global)++);
        task.push_back(task_of[static_cast<size_t>(ep)]);
      }
    }
    std::vector<TestColumn> cols{testing::float_list_column("action", act, 2, true),
                                 testing::float_list_column("observation.state", st, 3),
                                 testing::float_column("timestamp", ts),
                                 testing::int64_column("frame_index", frame),
                                 testing::int64_column("episode_index", episode, true),
                                 testing::int64_column("index", index),
                                 testing::int64_column("task_index", task, true)};
    testing::write_test_parquet_file(
        fmt::format("{}/data/chunk-000/file-{:03d}.parquet", root, file), cols,
        static_cast<int64_t>(frame.size()), o);
  }

  /// with_video: the `observation.images.top` video of every episode, consecutive in one H.264
  /// file at 10 fps and 32 × 32, global frame g being synthetic frame g, and the episode table's
  /// videos/... columns to go with it.
  bool with_video = false;

  std::vector<TestColumn> video_columns() const {
    std::vector<double> from, to;
    double t = 0;
    for (int64_t n : lengths) {
      from.push_back(t);
      t += static_cast<double>(n) / 10.0;
      to.push_back(t);
    }
    const std::string base = "videos/observation.images.top/";
    return {testing::int64_column(base + "chunk_index", {0, 0, 0}),
            testing::int64_column(base + "file_index", {0, 0, 0}),
            testing::float_column(base + "from_timestamp", from),
            testing::float_column(base + "to_timestamp", to)};
  }

  // files: episode → data file index. with_task_names: write the `tasks` column.
  void write(const std::string& root, const std::vector<int>& files, bool with_task_names) const {
    write_text(root + "/meta/info.json", R"({
      "codebase_version": "v3.0", "robot_type": "test_arm", "fps": 10, "chunks_size": 1000,
      "data_path": "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
      "features": {
        "action": {"dtype": "float32", "shape": [2], "names": {"motors": ["x", "y"]}},
        "observation.state": {"dtype": "float32", "shape": [3], "names": null},
        "observation.images.top": {"dtype": "video", "shape": [8, 8, 3]},
        "timestamp": {"dtype": "float32", "shape": [1]},
        "frame_index": {"dtype": "int64", "shape": [1]},
        "episode_index": {"dtype": "int64", "shape": [1]},
        "index": {"dtype": "int64", "shape": [1]},
        "task_index": {"dtype": "int64", "shape": [1]}
      }})");
    int64_t global = 0;
    std::vector<int64_t> from, to;
    for (int64_t ep = 0; ep < 3; ++ep) {
      from.push_back(ep == 0 ? 0 : to.back());
      to.push_back(from.back() + lengths[static_cast<size_t>(ep)]);
    }
    testing::TestWriteOptions o;
    o.codec = 1;  // snappy data, as LeRobot writes it
    o.rows_per_page = 4;
    for (int file = 0; file <= files.back(); ++file) {
      int64_t first = -1, last = -1;
      for (int64_t ep = 0; ep < 3; ++ep) {
        if (files[static_cast<size_t>(ep)] != file) continue;
        if (first < 0) first = ep;
        last = ep + 1;
      }
      write_data(root, file, first, last, &global, o);
    }
    std::vector<std::vector<std::string>> names;
    for (int64_t t : task_of) names.push_back({tasks[static_cast<size_t>(t)]});
    std::vector<TestColumn> episodes{
        testing::int64_column("episode_index", {0, 1, 2}),
        testing::int64_column("data/chunk_index", {0, 0, 0}),
        testing::int64_column("data/file_index", {files[0], files[1], files[2]}),
        testing::int64_column("dataset_from_index", from),
        testing::int64_column("dataset_to_index", to),
        testing::int64_column("length", lengths),
        testing::float_list_column("stats/action/mean", {1, 2, 3, 4, 5, 6}, 2)};
    if (with_task_names) episodes.push_back(testing::string_list_column("tasks", names, true));
    if (with_video) {
      for (TestColumn& c : video_columns()) episodes.push_back(std::move(c));
      fs::create_directories(root + "/videos/observation.images.top/chunk-000");
      testing::write_test_video(root + "/videos/observation.images.top/chunk-000/file-000.mp4", 12,
                                10, 32, 32);
    }
    testing::TestWriteOptions meta_options;
    meta_options.codec = 6;  // zstd
    meta_options.data_page_v2 = true;
    testing::write_test_parquet_file(root + "/meta/episodes/chunk-000/file-000.parquet", episodes,
                                     3, meta_options);
    testing::TestWriteOptions task_options;
    task_options.codec = 2;  // gzip
    testing::write_test_parquet_file(
        root + "/meta/tasks.parquet",
        {testing::int64_column("task_index", {0, 1}), testing::string_column("task", tasks)}, 2,
        task_options);
  }

  void expect(const Dataset& ds, const std::vector<int64_t>& indices) const {
    EXPECT_EQ(ds.format, "lerobot-v3.0");
    ASSERT_EQ(ds.episodes.size(), indices.size());
    for (size_t i = 0; i < indices.size(); ++i) {
      const Episode& ep = ds.episodes[i];
      const int64_t e = indices[i];
      EXPECT_EQ(ep.index, e);
      ASSERT_EQ(ep.num_frames(), lengths[static_cast<size_t>(e)]);
      ASSERT_EQ(ep.action_dim(), 2);
      EXPECT_EQ(ep.fs, 10.0);
      EXPECT_EQ(ep.action_names, (std::vector<std::string>{"x", "y"}));
      EXPECT_EQ(ep.task, tasks[static_cast<size_t>(task_of[static_cast<size_t>(e)])]);
      EXPECT_EQ(ep.metadata.at("lerobot_version"), "v3.0");
      EXPECT_EQ(ep.metadata.at("robot_type"), "test_arm");
      ASSERT_EQ(ep.observations.size(), 1u);
      const Array2f& st = ep.observations.at("observation.state");
      ASSERT_EQ(st.cols, 3);
      for (int64_t t = 0; t < ep.num_frames(); ++t) {
        for (int64_t d = 0; d < 2; ++d) ASSERT_EQ(ep.actions.at(t, d), action(e, t, d));
        for (int64_t d = 0; d < 3; ++d) ASSERT_EQ(st.at(t, d), state(e, t, d));
      }
      ep.validate();
    }
  }
};

TEST(LeRobotTest, V3DatasetInOneFile) {
  testing::ScratchDir dir;
  V3Dataset v3;
  v3.write(dir.path(), {0, 0, 0}, true);
  Dataset ds = read_lerobot(dir.path(), {});
  v3.expect(ds, {0, 1, 2});
  for (const Episode& ep : ds.episodes) {
    EXPECT_EQ(ep.source, dir.file("data/chunk-000/file-000.parquet"));
  }
  v3.expect(read_lerobot(dir.path(), select("1")), {1});
  v3.expect(read_lerobot(dir.path(), select("0,2")), {0, 2});
}

// A v3 video feature: every step gets the frame at its timestamp on the file's clock
// (from_timestamp + timestamp), checked against the frames the file was made from.
TEST(LeRobotTest, V3VideoFeatureFramesAlignWithSteps) {
  testing::ScratchDir dir;
  V3Dataset v3;
  v3.write(dir.path(), {0, 0, 0}, true);  // without videos: the feature is noted, not loaded
  Dataset plain = read_lerobot(dir.path(), {});
  EXPECT_TRUE(plain.episodes[0].images.empty());
  EXPECT_NE(plain.episodes[0].metadata.at("skipped_obs").find("no video file"), std::string::npos);

  v3.with_video = true;
  v3.write(dir.path(), {0, 0, 0}, true);
  Dataset ds = read_lerobot(dir.path(), {});
  int global = 0;
  for (const Episode& ep : ds.episodes) {
    const ImageStream& frames = ep.images.at("observation.images.top");
    ASSERT_EQ(frames.frames, ep.num_frames());
    EXPECT_EQ(frames.width, 32);
    for (int64_t t = 0; t < frames.frames; ++t, ++global) {
      const std::vector<uint8_t> want = testing::synthetic_frame(global, 32, 32);
      double diff = 0;
      for (int64_t k = 0; k < frames.frame_bytes(); ++k) {
        diff += std::abs(static_cast<double>(frames.frame(t)[k]) - want[static_cast<size_t>(k)]);
      }
      EXPECT_LT(diff / static_cast<double>(frames.frame_bytes()), 6.0)
          << "episode " << ep.index << " step " << t;
    }
    ep.validate();
  }
  LoadOptions scaled;
  scaled.video_width = 16;
  scaled.video_height = 16;
  EXPECT_EQ(read_lerobot(dir.path(), scaled).episodes[1].images.at("observation.images.top").width,
            16);
  LoadOptions none;
  none.load_images = false;
  EXPECT_TRUE(read_lerobot(dir.path(), none).episodes[1].images.empty());

  // A video shorter than its steps: the step and the file are named.
  testing::write_test_video(dir.file("videos/observation.images.top/chunk-000/file-000.mp4"), 10,
                            10, 32, 32);
  const std::string message = error_of([&] { read_lerobot(dir.path(), {}); });
  EXPECT_NE(message.find("episode 2 feature observation.images.top: step 1"), std::string::npos)
      << message;
  EXPECT_NE(message.find("file-000.mp4"), std::string::npos) << message;
}

TEST(LeRobotTest, IrregularTimestampColumnIsKept) {
  testing::ScratchDir dir;
  V3Dataset v3;
  v3.write(dir.path(), {0, 0, 0}, true);
  for (const Episode& ep : read_lerobot(dir.path(), {}).episodes) {
    EXPECT_FALSE(ep.has_timestamps());  // regular at fps: described by fs alone
  }
  v3.jitter = 0.03;  // odd frames 30 ms late: steps of 130 and 70 ms at 10 fps
  v3.write(dir.path(), {0, 0, 0}, true);
  Dataset ds = read_lerobot(dir.path(), {});
  v3.expect(ds, {0, 1, 2});
  for (const Episode& ep : ds.episodes) {
    ASSERT_EQ(ep.timestamps.size(), static_cast<size_t>(ep.num_frames()));
    for (int64_t t = 0; t < ep.num_frames(); ++t) {
      EXPECT_NEAR(ep.timestamps[static_cast<size_t>(t)], t / 10.0 + (t % 2 ? 0.03 : 0.0), 1e-6);
    }
    EXPECT_EQ(ep.fs, 10.0);  // fps stays the nominal rate
  }
  v3.jitter = -0.2;  // odd frames before the previous frame
  v3.write(dir.path(), {0, 0, 0}, true);
  std::string e = error_of([&] { read_lerobot(dir.path(), {}); });
  EXPECT_NE(e.find("episode 0 column 'timestamp': timestamp at step 1"), std::string::npos) << e;
}

TEST(LeRobotTest, V3DatasetAcrossFilesWithTasksFromTasksParquet) {
  testing::ScratchDir dir;
  V3Dataset v3;
  v3.write(dir.path(), {0, 0, 1}, false);
  Dataset ds = read_lerobot(dir.path(), {});
  v3.expect(ds, {0, 1, 2});
  EXPECT_EQ(ds.episodes[2].source, dir.file("data/chunk-000/file-001.parquet"));
  // Only the needed file is opened: with file-000 gone, episode 2 still loads.
  fs::remove(dir.file("data/chunk-000/file-000.parquet"));
  v3.expect(read_lerobot(dir.path(), select("2")), {2});
  std::string e = error_of([&] { read_lerobot(dir.path(), select("0")); });
  EXPECT_NE(e.find("file-000.parquet': missing data file"), std::string::npos) << e;
}

TEST(LeRobotTest, V3MetadataDisagreeingWithDataIsAnError) {
  testing::ScratchDir dir;
  V3Dataset v3;
  v3.lengths = {4, 5, 3};
  v3.write(dir.path(), {0, 0, 0}, true);
  // Rewrite the data with episode 1 one frame shorter than the metadata says.
  V3Dataset shorter = v3;
  shorter.lengths = {4, 4, 3};
  int64_t global = 0;
  shorter.write_data(dir.path(), 0, 0, 3, &global, {});
  std::string e = error_of([&] { read_lerobot(dir.path(), select("1")); });
  EXPECT_NE(e.find("episode 1 has 4 frames, the episode metadata says 5"), std::string::npos) << e;
}

// v2.1 video features: one MP4 per episode under the default video_path, no timestamp column
// (step t at t / fps), frames matched to the steps.
TEST(LeRobotTest, V2VideoPerEpisodeFile) {
  testing::ScratchDir dir;
  write_text(dir.file("meta/info.json"), R"({
    "codebase_version": "v2.1", "fps": 10, "chunks_size": 1000,
    "features": {"action": {"dtype": "float32", "shape": [1]},
                 "observation.images.wrist": {"dtype": "video", "shape": [32, 32, 3]}}})");
  write_text(dir.file("meta/episodes.jsonl"),
             "{\"episode_index\": 0, \"length\": 4}\n{\"episode_index\": 1, \"length\": 6}\n");
  for (int64_t ep = 0; ep < 2; ++ep) {
    const int64_t n = ep == 0 ? 4 : 6;
    std::vector<int64_t> frames(static_cast<size_t>(n));
    for (int64_t t = 0; t < n; ++t) frames[static_cast<size_t>(t)] = t;
    testing::write_test_parquet_file(
        dir.file(fmt::format("data/chunk-000/episode_{:06d}.parquet", ep)),
        {testing::float_list_column("action", std::vector<double>(static_cast<size_t>(n), 0.5), 1),
         testing::int64_column("frame_index", frames),
         testing::int64_column("episode_index", std::vector<int64_t>(frames.size(), ep))},
        n);
    const std::string video =
        dir.file(fmt::format("videos/chunk-000/observation.images.wrist/episode_{:06d}.mp4", ep));
    fs::create_directories(fs::path(video).parent_path());
    testing::write_test_video(video, static_cast<int>(n), 10, 32, 32, "libx264",
                              static_cast<int>(10 * ep));
  }
  Dataset ds = read_lerobot(dir.path(), {});
  for (const Episode& ep : ds.episodes) {
    const ImageStream& frames = ep.images.at("observation.images.wrist");
    ASSERT_EQ(frames.frames, ep.num_frames());
    for (int64_t t = 0; t < frames.frames; ++t) {
      const std::vector<uint8_t> want =
          testing::synthetic_frame(static_cast<int>(10 * ep.index + t), 32, 32);
      double diff = 0;
      for (int64_t k = 0; k < frames.frame_bytes(); ++k) {
        diff += std::abs(static_cast<double>(frames.frame(t)[k]) - want[static_cast<size_t>(k)]);
      }
      EXPECT_LT(diff / static_cast<double>(frames.frame_bytes()), 6.0)
          << "episode " << ep.index << " step " << t;
    }
  }
}

TEST(LeRobotTest, V2DatasetWithScalarObservationAndFrameIndexCheck) {
  testing::ScratchDir dir;
  write_text(dir.file("meta/info.json"), R"({
    "codebase_version": "v2.0", "fps": 15, "chunks_size": 2,
    "data_path": "data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet",
    "features": {"action": {"dtype": "float32", "shape": [1], "names": ["grip"]},
                 "observation.gripper": {"dtype": "float64", "shape": [1]}}})");
  write_text(dir.file("meta/episodes.jsonl"),
             "{\"episode_index\": 0, \"length\": 2}\n\n{\"episode_index\": 2, \"length\": 3}\n");
  write_text(dir.file("meta/tasks.jsonl"), "{\"task_index\": 4, \"task\": \"grip\"}\n");
  auto write_episode = [&](int64_t ep, std::vector<int64_t> frames) {
    std::vector<double> act, grip;
    for (size_t t = 0; t < frames.size(); ++t) {
      act.push_back(static_cast<float>(t));
      grip.push_back(0.25 * static_cast<double>(t));
    }
    testing::write_test_parquet_file(
        dir.file(fmt::format("data/chunk-{:03d}/episode_{:06d}.parquet", ep / 2, ep)),
        {testing::float_list_column("action", act, 1),
         testing::double_column("observation.gripper", grip),
         testing::int64_column("frame_index", frames),
         testing::int64_column("episode_index", std::vector<int64_t>(frames.size(), ep)),
         testing::int64_column("task_index", std::vector<int64_t>(frames.size(), 4))},
        static_cast<int64_t>(frames.size()));
  };
  write_episode(0, {0, 1});
  write_episode(2, {0, 1, 2});
  Dataset ds = read_lerobot(dir.path(), {});
  EXPECT_EQ(ds.format, "lerobot-v2.1");
  ASSERT_EQ(ds.episodes.size(), 2u);
  EXPECT_EQ(ds.episodes[1].index, 2);
  EXPECT_EQ(ds.episodes[1].task, "grip");  // from tasks.jsonl through task_index
  EXPECT_EQ(ds.episodes[1].metadata.at("lerobot_version"), "v2.0");
  EXPECT_NE(ds.episodes[1].source.find("data/chunk-001/episode_000002.parquet"), std::string::npos);
  const Array2f& grip = ds.episodes[1].observations.at("observation.gripper");
  ASSERT_EQ(grip.cols, 1);
  EXPECT_EQ(grip.at(2, 0), 0.5f);

  write_episode(2, {0, 2, 1});
  std::string e = error_of([&] { read_lerobot(dir.path(), select("2")); });
  EXPECT_NE(e.find("episode 2 frame 1 has frame_index 2, expected 1"), std::string::npos) << e;

  write_text(dir.file("meta/episodes.jsonl"),
             "{\"episode_index\": 0, \"length\": 2}\n{\"episode_index\": 2, \"len");
  e = error_of([&] { read_lerobot(dir.path(), {}); });
  EXPECT_NE(e.find("episodes.jsonl' line 2: malformed JSON"), std::string::npos) << e;
}

}  // namespace
}  // namespace trajcat::data
