// trajcat bench-codecs end to end through the binary: outputs, resume, separate test files, and
// its errors. (Build the trajcat target first: this executable runs it.)

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include <nlohmann/json.hpp>

#include "support/test_support.h"

namespace trajcat {
namespace {

namespace fs = std::filesystem;
using testing::run_command;
using testing::ScratchDir;

std::string trajcat(const std::string& args) { return testing::trajcat_binary() + " " + args; }

/// Four episodes of smooth 2-D motion, 3 s at 20 Hz.
std::string write_csv(const ScratchDir& dir) {
  std::ofstream out(dir.file("demo.csv"));
  out << "episode,time,action_0,action_1\n";
  for (int e = 0; e < 4; ++e) {
    for (int t = 0; t < 60; ++t) {
      double s = t / 20.0;
      out << e << "," << s << "," << std::sin(1.3 * s + e) << ","
          << 0.5 * std::cos(0.7 * s) * (1 + 0.2 * e) << "\n";
    }
  }
  return dir.file("demo.csv");
}

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(BenchCodecsCliTest, RawAndDctOutputsAndResume) {
  ScratchDir dir;
  std::string csv = write_csv(dir);
  std::string out = dir.file("bench");
  std::string args = "bench-codecs --data " + csv + " --fs 10,20 --out " + out +
                     " --test-episodes 3 --codecs raw,dct --sweep dct:coefficients=2,4 "
                     "--threads 1 --timing-repeats 3";
  auto run = run_command(trajcat(args));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("| demo | 20 | dct | coefficients=4 | 8 | 8 |"), std::string::npos)
      << run.output;
  for (const char* f :
       {"results.csv", "results.md", "results.json", "rd.png", "bench.log", "codecs/raw.codec",
        "codecs/raw.json", "codecs/dct_M=2.codec", "codecs/dct_M=4.codec"}) {
    EXPECT_TRUE(fs::exists(out + "/" + f)) << f << "\n" << run.output;
  }
  auto json = nlohmann::json::parse(slurp(out + "/results.json"));
  ASSERT_EQ(json["results"].size(), 6u);  // (raw + 2 dct) × 2 rates
  EXPECT_EQ(json["results"][0]["codec"], "raw");
  EXPECT_EQ(json["results"][0]["fs"], 10.0);
  EXPECT_EQ(json["config"]["datasets"][0]["train_episodes"], 3);
  EXPECT_EQ(json["config"]["datasets"][0]["test_episodes"], 1);
  EXPECT_EQ(slurp(out + "/rd.png").substr(1, 3), "PNG");

  auto again = run_command(trajcat(args + " --quiet"));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(slurp(out + "/bench.log").find("reusing"), std::string::npos);
  json = nlohmann::json::parse(slurp(out + "/results.json"));
  EXPECT_TRUE(json["results"][0]["reused"].get<bool>());

  // A fitted codec file is measured as is, next to the fitted variants.
  auto with_file = run_command(trajcat("bench-codecs --data " + csv + " --fs 10,20 --out " +
                                       dir.file("bench-file") + " --test-episodes 3 --codecs raw " +
                                       "--codec-file " + out + "/codecs/dct_M=4.codec --quiet " +
                                       "--threads 1 --timing-repeats 3"));
  ASSERT_EQ(with_file.exit_code, 0) << with_file.output;
  EXPECT_NE(with_file.output.find("| demo | 20 | dct | dct M=4 (file) | 8 | 8 |"),
            std::string::npos)
      << with_file.output;

  // Two files of the same codec label (a pretrained and a fine-tuned tokenizer, say) are told
  // apart by their file names.
  std::filesystem::copy_file(out + "/codecs/dct_M=4.codec", dir.file("tuned.codec"));
  auto two_files = run_command(trajcat(
      "bench-codecs --data " + csv + " --fs 10,20 --out " + dir.file("bench-two") +
      " --test-episodes 3 --codecs raw --codec-file " + out + "/codecs/dct_M=4.codec " +
      "--codec-file " + dir.file("tuned.codec") + " --quiet --threads 1 --timing-repeats 3"));
  ASSERT_EQ(two_files.exit_code, 0) << two_files.output;
  EXPECT_NE(two_files.output.find("dct M=4 (file dct_M=4.codec)"), std::string::npos)
      << two_files.output;
  EXPECT_NE(two_files.output.find("dct M=4 (file tuned.codec)"), std::string::npos)
      << two_files.output;
  // Files of one name in two directories (two runs' cat.ckpt) by as much path as it takes.
  std::filesystem::create_directories(dir.file("run-a"));
  std::filesystem::create_directories(dir.file("run-b"));
  std::filesystem::copy_file(dir.file("tuned.codec"), dir.file("run-a/m.codec"));
  std::filesystem::copy_file(dir.file("tuned.codec"), dir.file("run-b/m.codec"));
  auto same_name = run_command(trajcat(
      "bench-codecs --data " + csv + " --fs 10,20 --out " + dir.file("bench-dirs") +
      " --test-episodes 3 --codecs raw --codec-file " + dir.file("run-a/m.codec") +
      " --codec-file " + dir.file("run-b/m.codec") + " --quiet --threads 1 --timing-repeats 3"));
  ASSERT_EQ(same_name.exit_code, 0) << same_name.output;
  EXPECT_NE(same_name.output.find("dct M=4 (file run-a/m.codec)"), std::string::npos)
      << same_name.output;
  EXPECT_NE(same_name.output.find("dct M=4 (file run-b/m.codec)"), std::string::npos)
      << same_name.output;

  // Other rates with the same --out: the stored codecs do not match.
  auto other = run_command(trajcat("bench-codecs --data " + csv + " --fs 10,40 --out " + out +
                                   " --test-episodes 3 --codecs raw --quiet"));
  EXPECT_NE(other.exit_code, 0);
  EXPECT_NE(other.output.find("fitted with other settings"), std::string::npos) << other.output;
}

TEST(BenchCodecsCliTest, RefineStepsAddRefinedRowsForCatFiles) {
  ScratchDir dir;
  std::string csv = write_csv(dir);
  const std::string ckpt = dir.file("cat.ckpt");
  auto train = run_command(trajcat("train-tokenizer --data " + csv + " --out " + ckpt +
                                   " --preset tiny --fs-mix 10,20 --steps 30 --batch 8 "
                                   "--episodes 0-2 --threads 1"));
  ASSERT_EQ(train.exit_code, 0) << train.output;
  const std::string out = dir.file("bench");
  auto run = run_command(
      trajcat("bench-codecs --data " + csv + " --fs 10,20 --out " + out +
              " --test-episodes 3 --codecs dct --sweep dct:coefficients=4 --codec-file " + ckpt +
              " --refine-steps 8 --no-plot --quiet --threads 1 --timing-repeats 2"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  // One row per rate for the encoder's latents and one for the refined ones; none for the dct.
  std::map<std::string, std::map<double, double>> nmse;
  const auto report =
      nlohmann::json::parse(slurp(out + "/results.json"));  // kept: rows refer into it
  for (const auto& r : report["results"]) {
    nmse[r["label"].get<std::string>()][r["fs"].get<double>()] = r["nmse"].get<double>();
  }
  ASSERT_EQ(nmse.size(), 3u) << run.output;
  ASSERT_TRUE(nmse.count("cat K=4 (file)") && nmse.count("cat K=4 refine=8 (file)")) << run.output;
  for (double fs : {10.0, 20.0}) {
    EXPECT_LE(nmse["cat K=4 refine=8 (file)"][fs], nmse["cat K=4 (file)"][fs] * (1 + 1e-6));
  }
}

TEST(BenchCodecsCliTest, SeparateTestFile) {
  ScratchDir dir;
  std::string csv = write_csv(dir);
  auto convert = run_command(trajcat("convert " + csv + " " + dir.file("demo.hdf5")));
  ASSERT_EQ(convert.exit_code, 0) << convert.output;
  std::string out = dir.file("bench");
  auto run = run_command(trajcat("bench-codecs --data " + csv +
                                 " --train-episodes 0-2 "
                                 "--test-data " +
                                 dir.file("demo.hdf5") +
                                 " --test-episodes 3 --fs 20 --codecs raw --name synth --out " +
                                 out + " --no-plot --quiet --timing-repeats 2"));
  ASSERT_EQ(run.exit_code, 0) << run.output;
  EXPECT_NE(run.output.find("| synth | 20 | raw | - | 40 | 40 |"), std::string::npos) << run.output;
  EXPECT_FALSE(fs::exists(out + "/rd.png"));
  EXPECT_TRUE(fs::exists(out + "/results.md"));
}

TEST(BenchCodecsCliTest, Errors) {
  ScratchDir dir;
  std::string csv = write_csv(dir);
  auto no_split = run_command(
      trajcat("bench-codecs --data " + csv + " --fs 20 --out " + dir.file("o") + " --codecs raw"));
  EXPECT_NE(no_split.exit_code, 0);
  EXPECT_NE(no_split.output.find("--test-episodes"), std::string::npos) << no_split.output;

  auto unknown = run_command(trajcat("bench-codecs --data " + csv + " --fs 20 --out " +
                                     dir.file("o") + " --test-episodes 3 --codecs nope"));
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_NE(unknown.output.find("unknown codec 'nope'"), std::string::npos) << unknown.output;

  auto bad_sweep = run_command(trajcat("bench-codecs --data " + csv + " --fs 20 --out " +
                                       dir.file("o") + " --test-episodes 3 --sweep dct:M"));
  EXPECT_NE(bad_sweep.exit_code, 0);
  EXPECT_NE(bad_sweep.output.find("not key=value"), std::string::npos) << bad_sweep.output;

  auto bad_rate = run_command(trajcat("bench-codecs --data " + csv + " --fs 20,x --out " +
                                      dir.file("o") + " --test-episodes 3 --codecs raw"));
  EXPECT_NE(bad_rate.exit_code, 0);
  EXPECT_NE(bad_rate.output.find("--fs"), std::string::npos) << bad_rate.output;

  auto out_of_range = run_command(trajcat("bench-codecs --data " + csv + " --fs 20 --out " +
                                          dir.file("o") + " --test-episodes 7 --codecs raw"));
  EXPECT_NE(out_of_range.exit_code, 0) << out_of_range.output;
  EXPECT_FALSE(fs::exists(dir.file("o")));
}

}  // namespace
}  // namespace trajcat
