// A jittered 1 kHz CSV log through the binary: inspect reports the jitter, resample puts it on a
// uniform grid, train-tokenizer trains on its timed windows, encode encodes them at their
// recorded times and decode reproduces those times.

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "support/jittered_log.h"
#include "support/test_support.h"

namespace trajcat {
namespace {

using testing::run_command;
using testing::ScratchDir;

std::string trajcat(const std::string& args) { return testing::trajcat_binary() + " " + args; }

constexpr int64_t kFrames = 2000;

/// 2000 rows of a jittered 1 kHz log (steps 0.2–4 ms): time, x = sin(3 t), y = cos(2 t).
std::string write_log(const ScratchDir& dir, const std::vector<double>& times) {
  std::ofstream out(dir.file("log.csv"));
  out << "time,action_0,action_1\n";
  for (double t : times) {
    out << fmt::format("{:.9f},{:.6f},{:.6f}\n", t, std::sin(3 * t), std::cos(2 * t));
  }
  return dir.file("log.csv");
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

TEST(TimestampsCliTest, InspectResampleAndEncodeAJitteredLog) {
  ScratchDir dir;
  const std::vector<double> times = testing::jittered_times(kFrames);
  const std::string csv = write_log(dir, times);

  auto inspect = run_command(trajcat("inspect " + csv));
  ASSERT_EQ(inspect.exit_code, 0) << inspect.output;
  EXPECT_NE(inspect.output.find("timestamps:   irregular in 1 of 1 episodes: steps 0.2–4 ms"),
            std::string::npos)
      << inspect.output;
  auto inspect_json = run_command(trajcat("inspect --json " + csv));
  ASSERT_EQ(inspect_json.exit_code, 0) << inspect_json.output;
  nlohmann::json stats = nlohmann::json::parse(inspect_json.output);
  EXPECT_EQ(stats["timestamps"]["irregular_episodes"], 1);
  EXPECT_NEAR(stats["timestamps"]["min_step_s"].get<double>(), 0.0002, 1e-8);
  EXPECT_NEAR(stats["timestamps"]["max_step_s"].get<double>(), 0.004, 1e-8);
  const double nominal = stats["rates_hz"][0].get<double>();  // the mean rate, ≈ 962 Hz
  EXPECT_NEAR(nominal, (kFrames - 1) / (times.back() - times.front()), 0.1);

  const std::string out50 = dir.file("log50.hdf5");
  auto resample = run_command(trajcat("resample " + csv + " " + out50 + " --fs 50"));
  ASSERT_EQ(resample.exit_code, 0) << resample.output;
  auto uniform = run_command(trajcat("inspect --json " + out50));
  ASSERT_EQ(uniform.exit_code, 0) << uniform.output;
  nlohmann::json u = nlohmann::json::parse(uniform.output);
  EXPECT_EQ(u["rates_hz"][0], 50.0);
  EXPECT_EQ(u["timestamps"]["irregular_episodes"], 0);
  const int64_t rows = static_cast<int64_t>(std::floor((times.back() - times.front()) * 50)) + 1;
  EXPECT_EQ(u["frames"], rows);
  // convert keeps the timestamps; --fs gives the nominal rate of the jittered log.
  auto convert = run_command(trajcat("convert " + csv + " " + dir.file("log.hdf5") + " --fs 1000"));
  ASSERT_EQ(convert.exit_code, 0) << convert.output;
  auto kept = run_command(trajcat("inspect " + dir.file("log.hdf5")));
  EXPECT_NE(kept.output.find("rate:         1000 Hz"), std::string::npos) << kept.output;
  EXPECT_NE(kept.output.find("irregular in 1 of 1 episodes"), std::string::npos) << kept.output;
  auto far = run_command(trajcat("convert " + csv + " " + dir.file("far.hdf5") + " --fs 50"));
  EXPECT_NE(far.exit_code, 0);
  EXPECT_NE(far.output.find("on average (irregular steps) but 50 Hz was given"), std::string::npos)
      << far.output;

  // A tiny tokenizer trained on the log's own 0.1 s windows (at their times), then encode.
  const std::string ckpt = dir.file("cat.ckpt");
  auto train = run_command(trajcat("train-tokenizer --data " + csv + " --out " + ckpt +
                                   " --preset tiny --window 0.1 --steps 3 --batch 2 --warmup 1 "
                                   "--threads 1 --quiet"));
  ASSERT_EQ(train.exit_code, 0) << train.output;
  auto enc = run_command(trajcat("encode --ckpt " + ckpt + " --data " + csv + " --out " +
                                 dir.file("z.json") + " --threads 1"));
  ASSERT_EQ(enc.exit_code, 0) << enc.output;
  nlohmann::json z = read_json(dir.file("z.json"));
  const int64_t n = std::llround(nominal * 0.1);
  ASSERT_EQ(z["chunks"].size(), static_cast<size_t>((kFrames + n - 1) / n));
  const nlohmann::json& second = z["chunks"][1];
  EXPECT_EQ(second["start"], n);
  EXPECT_NEAR(second["t0"].get<double>(), times[static_cast<size_t>(n)] - times[0], 1e-9);
  ASSERT_EQ(second["timestamps"].size(), static_cast<size_t>(n));
  EXPECT_NEAR(second["timestamps"][5].get<double>(),
              times[static_cast<size_t>(n + 5)] - times[static_cast<size_t>(n)], 1e-9);

  // decode without --fs decodes every chunk at its recorded times.
  auto dec = run_command(trajcat("decode --ckpt " + ckpt + " --latents " + dir.file("z.json") +
                                 " --out " + dir.file("a.csv") + " --threads 1"));
  ASSERT_EQ(dec.exit_code, 0) << dec.output;
  std::ifstream ain(dir.file("a.csv"));
  std::string line;
  std::getline(ain, line);  // header
  int64_t row = 0;
  while (std::getline(ain, line)) {
    std::istringstream fields(line);
    std::string episode, start, time;
    std::getline(fields, episode, ',');
    std::getline(fields, start, ',');
    std::getline(fields, time, ',');
    ASSERT_LT(row, kFrames);
    EXPECT_NEAR(std::stod(time), times[static_cast<size_t>(row)] - times[0], 1e-6) << line;
    ++row;
  }
  EXPECT_EQ(row, kFrames);
}

}  // namespace
}  // namespace trajcat
