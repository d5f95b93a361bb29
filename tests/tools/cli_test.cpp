// End-to-end tests of the trajcat binary: the commands a user types, their exit codes and
// one-line errors, and that failures leave no output file behind.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "support/test_support.h"

namespace trajcat {
namespace {

namespace fs = std::filesystem;
using testing::run_command;
using testing::ScratchDir;

std::string trajcat(const std::string& args) { return testing::trajcat_binary() + " " + args; }

int count_lines(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

void expect_one_line_error(const testing::CommandResult& r, const std::string& needle) {
  EXPECT_NE(r.exit_code, 0) << r.output;
  EXPECT_EQ(count_lines(r.output), 1) << r.output;
  EXPECT_NE(r.output.find("error"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos)
      << "expected '" << needle << "' in: " << r.output;
}

bool directory_is_empty(const std::string& dir) { return fs::is_empty(dir); }

TEST(CliTest, HelpOnEverySubcommand) {
  for (const char* sub : {"inspect", "convert", "resample"}) {
    auto r = run_command(trajcat(std::string(sub) + " --help"));
    EXPECT_EQ(r.exit_code, 0) << sub << ": " << r.output;
    EXPECT_NE(r.output.find("Usage"), std::string::npos) << r.output;
  }
  auto r = run_command(trajcat("--help"));
  EXPECT_EQ(r.exit_code, 0);
  for (const char* sub : {"inspect", "convert", "resample"}) {
    EXPECT_NE(r.output.find(sub), std::string::npos) << r.output;
  }
}

TEST(CliTest, InspectG1ReportsTheDataset) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  auto r = run_command(trajcat("inspect --json " + testing::shared_data("lerobot-g1-pick-bottle")));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["episodes"], 100);
  EXPECT_EQ(j["frames"], 35965);
  EXPECT_EQ(j["rates_hz"], nlohmann::json::array({30.0}));
  EXPECT_EQ(j["action_dim"], 26);
  EXPECT_EQ(j["nonfinite"], 0);
  EXPECT_EQ(j["action"][0]["name"], "kLeftShoulderPitch");
}

TEST(CliTest, InspectWorksOnEverySharedSet) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  std::vector<std::string> sets = {"lerobot-g1-pick-bottle",
                                   "pusht-zarr/pusht_cchi_v7_replay.zarr"};
  for (const char* task : {"lift", "stack", "nut-assembly", "pick-place", "door", "wipe"}) {
    sets.push_back(std::string("robosuite-demos/") + task + "/demo.hdf5");
  }
  for (const auto& set : sets) {
    auto r = run_command(trajcat("inspect " + testing::shared_data(set)));
    EXPECT_EQ(r.exit_code, 0) << set << ": " << r.output;
    EXPECT_NE(r.output.find("episodes:"), std::string::npos) << r.output;
  }
  auto pusht = run_command(trajcat("inspect --json --fs 10 " +
                                   testing::shared_data("pusht-zarr/pusht_cchi_v7_replay.zarr")));
  ASSERT_EQ(pusht.exit_code, 0) << pusht.output;
  auto j = nlohmann::json::parse(pusht.output);
  EXPECT_EQ(j["episodes"], 206);
  EXPECT_EQ(j["frames"], 25650);
  EXPECT_EQ(j["action_dim"], 2);
}

TEST(CliTest, ConvertedG1HasTheSameStatistics) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  ScratchDir dir;
  std::string g1 = testing::shared_data("lerobot-g1-pick-bottle");
  auto c = run_command(trajcat("convert " + g1 + " " + dir.file("g1.hdf5")));
  ASSERT_EQ(c.exit_code, 0) << c.output;
  auto a = run_command(trajcat("inspect --json " + g1));
  auto b = run_command(trajcat("inspect --json " + dir.file("g1.hdf5")));
  ASSERT_EQ(a.exit_code, 0) << a.output;
  ASSERT_EQ(b.exit_code, 0) << b.output;
  auto ja = nlohmann::json::parse(a.output), jb = nlohmann::json::parse(b.output);
  for (const char* key : {"episodes", "frames", "rates_hz", "action_dim", "action", "nonfinite",
                          "observations", "episode_frames"}) {
    EXPECT_EQ(ja[key], jb[key]) << key;
  }
}

TEST(CliTest, ResampleChangesTheRate) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  ScratchDir dir;
  std::string g1 = testing::shared_data("lerobot-g1-pick-bottle");
  auto c = run_command(
      trajcat("resample " + g1 + " " + dir.file("g1-10.hdf5") + " --fs 10 --episodes 0-4"));
  ASSERT_EQ(c.exit_code, 0) << c.output;
  auto b = run_command(trajcat("inspect --json " + dir.file("g1-10.hdf5")));
  ASSERT_EQ(b.exit_code, 0) << b.output;
  auto j = nlohmann::json::parse(b.output);
  EXPECT_EQ(j["episodes"], 5);
  EXPECT_EQ(j["rates_hz"], nlohmann::json::array({10.0}));
}

TEST(CliTest, MissingPathIsAOneLineError) {
  expect_one_line_error(run_command(trajcat("inspect /no/such/dataset")), "/no/such/dataset");
}

TEST(CliTest, UnknownFormatIsAOneLineError) {
  ScratchDir dir;
  std::ofstream(dir.file("notes.txt")) << "hello\n";
  expect_one_line_error(run_command(trajcat("inspect " + dir.file("notes.txt"))),
                        "unknown dataset format");
}

TEST(CliTest, ImpossibleRateIsAnError) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  ScratchDir dir;
  std::string g1 = testing::shared_data("lerobot-g1-pick-bottle");
  for (const char* rate : {"0", "-5", "nan"}) {
    auto r = run_command(trajcat("resample " + g1 + " " + dir.file("x.hdf5") + " --fs " + rate));
    EXPECT_NE(r.exit_code, 0) << rate << ": " << r.output;
  }
  EXPECT_TRUE(directory_is_empty(dir.path()));
}

TEST(CliTest, NonFiniteActionsNameEpisodeAndStep) {
  ScratchDir dir;
  std::ofstream(dir.file("nan.csv")) << "time,action_0,action_1\n0,1,2\n0.1,1,2\n0.2,nan,2\n";
  auto r = run_command(trajcat("convert " + dir.file("nan.csv") + " " + dir.file("out.hdf5")));
  expect_one_line_error(r, "step 2");
  EXPECT_FALSE(fs::exists(dir.file("out.hdf5")));
  auto i = run_command(trajcat("inspect " + dir.file("nan.csv")));
  EXPECT_NE(i.exit_code, 0);
  EXPECT_NE(i.output.find("nonfinite:    1"), std::string::npos) << i.output;
}

TEST(CliTest, CorruptParquetFailsCleanlyAndWritesNothing) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  ScratchDir dir;
  std::string src = testing::shared_data("lerobot-g1-pick-bottle");
  fs::path copy = fs::path(dir.path()) / "g1";
  fs::create_directories(copy / "data");
  fs::copy(fs::path(src) / "meta", copy / "meta", fs::copy_options::recursive);
  fs::copy(fs::path(src) / "data", copy / "data", fs::copy_options::recursive);
  for (auto& p : fs::recursive_directory_iterator(copy)) {
    fs::permissions(p.path(), fs::perms::owner_write, fs::perm_options::add);
  }
  fs::path victim = copy / "data" / "chunk-000" / "episode_000003.parquet";
  auto size = fs::file_size(victim);
  fs::resize_file(victim, size / 2);
  auto r = run_command(trajcat("convert " + copy.string() + " " + dir.file("out.hdf5")));
  expect_one_line_error(r, "episode_000003.parquet");
  EXPECT_FALSE(fs::exists(dir.file("out.hdf5")));
}

TEST(CliTest, CorruptInfoJsonNamesTheFile) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  ScratchDir dir;
  fs::path copy = fs::path(dir.path()) / "g1";
  fs::create_directories(copy / "meta");
  std::ofstream(copy / "meta" / "info.json") << "{\"codebase_version\": \"v2.1\", \"fps\": 30,";
  auto r = run_command(trajcat("inspect " + copy.string()));
  expect_one_line_error(r, "info.json");
}

TEST(CliTest, RateMissingForRobosuiteConvertAsksForFs) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  ScratchDir dir;
  auto r = run_command(trajcat("convert " + testing::shared_data("robosuite-demos/lift/demo.hdf5") +
                               " " + dir.file("lift.hdf5")));
  expect_one_line_error(r, "--fs");
  EXPECT_FALSE(fs::exists(dir.file("lift.hdf5")));
  auto ok =
      run_command(trajcat("convert " + testing::shared_data("robosuite-demos/lift/demo.hdf5") +
                          " " + dir.file("lift.hdf5") + " --fs 20"));
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
}

TEST(CliTest, FramesSplitsADemonstrationIntoTwoParts) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  ScratchDir dir;
  const std::string door = testing::shared_data("robosuite-demos/door/demo.hdf5");
  auto head = run_command(
      trajcat("convert " + door + " " + dir.file("head.hdf5") + " --fs 20 --frames 0:174"));
  ASSERT_EQ(head.exit_code, 0) << head.output;
  auto tail = run_command(trajcat("resample " + door + " " + dir.file("tail.hdf5") +
                                  " --input-fs 20 --fs 20 --frames 174:"));
  ASSERT_EQ(tail.exit_code, 0) << tail.output;
  auto all = nlohmann::json::parse(run_command(trajcat("inspect --json " + door)).output);
  auto h =
      nlohmann::json::parse(run_command(trajcat("inspect --json " + dir.file("head.hdf5"))).output);
  auto t =
      nlohmann::json::parse(run_command(trajcat("inspect --json " + dir.file("tail.hdf5"))).output);
  EXPECT_EQ(h["frames"], 174);
  EXPECT_EQ(h["frames"].get<int>() + t["frames"].get<int>(), all["frames"].get<int>());
  EXPECT_EQ(t["action_dim"], 7);

  for (const char* bad : {"5:3", "a:b", ":4", "4", "-2:3", "0:999"}) {
    auto r = run_command(
        trajcat("convert " + door + " " + dir.file("bad.hdf5") + " --fs 20 --frames " + bad));
    expect_one_line_error(r, bad == std::string("0:999") ? "frames 0:999" : "--frames");
    EXPECT_FALSE(fs::exists(dir.file("bad.hdf5"))) << bad;
  }
}

TEST(CliTest, BadActionKindsAreAnError) {
  ScratchDir dir;
  std::ofstream(dir.file("a.csv")) << "time,action_0,action_1\n0,1,2\n0.1,1,2\n";
  auto r = run_command(trajcat("inspect " + dir.file("a.csv") + " --action-kinds delta*3"));
  expect_one_line_error(r, "3 kinds");
}

}  // namespace
}  // namespace trajcat
