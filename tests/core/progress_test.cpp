#include "trajcat/core/progress.h"

#include <gtest/gtest.h>

#include <fstream>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

namespace trajcat {
namespace {

TEST(ProgressTest, FormatsDurations) {
  EXPECT_EQ(format_duration(12.4), "12s");
  EXPECT_EQ(format_duration(185), "3m05s");
  EXPECT_EQ(format_duration(3720), "1h02m");
  EXPECT_EQ(format_duration(-1), "?");
}

TEST(ProgressTest, JsonlAppendsOneObjectPerLine) {
  testing::ScratchDir dir;
  {
    JsonlWriter w(dir.file("m.jsonl"), false);
    w.write({{"step", 1}, {"loss", 0.5}});
    w.write({{"step", 2}, {"loss", 0.25}});
  }
  {
    JsonlWriter w(dir.file("m.jsonl"), true);
    w.write({{"step", 3}});
  }
  std::ifstream in(dir.file("m.jsonl"));
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    auto j = nlohmann::json::parse(line);
    EXPECT_EQ(j["step"], ++n);
  }
  EXPECT_EQ(n, 3);
  JsonlWriter fresh(dir.file("m.jsonl"), false);
  EXPECT_TRUE(read_file(dir.file("m.jsonl")).empty());
}

TEST(ProgressTest, UnwritableMetricsFileIsAnError) {
  EXPECT_THROW(JsonlWriter("/nonexistent-dir/m.jsonl", false), Error);
}

TEST(ProgressTest, LinePrintsStepRateAndEta) {
  ::testing::internal::CaptureStderr();
  ProgressLine p("train", 4, 0.0);
  for (int i = 1; i <= 4; ++i) p.update(i, {{"loss", 1.0 / i}});
  p.finish();
  std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_NE(err.find("train 4/4 loss 0.25"), std::string::npos) << err;
  EXPECT_NE(err.find("it/s"), std::string::npos) << err;
  EXPECT_NE(err.find("ETA 0s"), std::string::npos) << err;
}

}  // namespace
}  // namespace trajcat
