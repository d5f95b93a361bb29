// Issue 17, as a user would hit it: commands that must never destroy their input, flags with
// impossible values, the flag library's own errors, and corrupt files. Each case must end in
// one line "trajcat: error: ..." with exit status 1 and leave the input byte-identical.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"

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

/// Exit 1, exactly one line "trajcat: error: ...", shorter than ~300 characters, with `needle`.
void expect_clean_error(const std::string& args, const std::string& needle) {
  auto r = run_command(trajcat(args));
  EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.output;
  EXPECT_EQ(count_lines(r.output), 1) << args << "\n" << r.output;
  EXPECT_EQ(r.output.rfind("trajcat: error: ", 0), 0u) << args << "\n" << r.output;
  EXPECT_LT(r.output.size(), 340u) << args << "\n" << r.output;
  EXPECT_NE(r.output.find(needle), std::string::npos)
      << args << "\nexpected '" << needle << "' in: " << r.output;
}

/// A small robomimic file made from a CSV (20 Hz, 40 steps).
std::string make_dataset(const ScratchDir& dir) {
  std::ofstream csv(dir.file("src.csv"));
  csv << "time,action_0,action_1\n";
  for (int t = 0; t < 40; ++t) csv << t * 0.05 << "," << t * 0.01 << "," << -t * 0.02 << "\n";
  csv.close();
  const std::string x = dir.file("x.hdf5");
  auto r = run_command(trajcat("convert " + dir.file("src.csv") + " " + x));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return x;
}

TEST(HostileCliTest, CommandsRefuseToWriteOverTheirInput) {
  ScratchDir dir;
  const std::string x = make_dataset(dir);
  const std::string before = read_file(x);
  fs::create_symlink(x, dir.file("link.hdf5"));
  fs::create_hard_link(x, dir.file("hard.hdf5"));
  const std::string same_by_dots = dir.path() + "/./x.hdf5";
  expect_clean_error("convert " + x + " " + x, "is the input");
  expect_clean_error("convert " + x + " " + same_by_dots, "is the input");
  expect_clean_error("convert " + x + " " + dir.file("link.hdf5"), "is the input");
  expect_clean_error("convert " + x + " " + dir.file("hard.hdf5"), "is the input");
  expect_clean_error("convert " + x + " " + x + " --overwrite", "is the input");
  expect_clean_error("resample " + x + " " + x + " --fs 15", "is the input");
  EXPECT_EQ(read_file(x), before);
}

TEST(HostileCliTest, ConvertRefusesToReplaceAnotherKindOfFileUnlessOverwrite) {
  ScratchDir dir;
  const std::string x = make_dataset(dir);
  write_file_atomic(dir.file("c.ckpt"), std::string("TJCKPT01") + std::string(40, '\0'));
  const std::string before = read_file(dir.file("c.ckpt"));
  fs::rename(dir.file("c.ckpt"), dir.file("ckpt.hdf5"));
  expect_clean_error("convert " + x + " " + dir.file("ckpt.hdf5"), "a trajcat checkpoint");
  EXPECT_EQ(read_file(dir.file("ckpt.hdf5")), before);
  auto r = run_command(trajcat("convert " + x + " " + dir.file("ckpt.hdf5") + " --overwrite"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(HostileCliTest, RatesOutsideThePhysicalRangeAreRefused) {
  ScratchDir dir;
  const std::string x = make_dataset(dir);
  for (const char* rate : {"0", "1e9", "1e-300", "-5", "nan", "inf"}) {
    expect_clean_error("resample " + x + " " + dir.file("o.hdf5") + " --fs " + rate, "--fs");
  }
  expect_clean_error("inspect " + dir.file("src.csv") + " --fs 0", "--fs");
  expect_clean_error("sim collect --task lift --out " + dir.file("c.hdf5") + " --fs 1e9", "--fs");
  EXPECT_FALSE(fs::exists(dir.file("o.hdf5")));
}

TEST(HostileCliTest, EpisodeListsAndCountsAreChecked) {
  ScratchDir dir;
  const std::string x = make_dataset(dir);
  expect_clean_error("convert " + x + " " + dir.file("o.hdf5") + " --episodes ''", "--episodes");
  expect_clean_error("convert " + x + " " + dir.file("o.hdf5") + " --episodes 0,0,0",
                     "selected twice");
  expect_clean_error("convert " + x + " " + dir.file("o.hdf5") + " --episodes 0-3,2",
                     "selected twice");
  expect_clean_error("sim collect --task lift --out " + dir.file("c.hdf5") + " --episodes 0",
                     "--episodes");
  EXPECT_FALSE(fs::exists(dir.file("o.hdf5")));
}

TEST(HostileCliTest, FlagLibraryErrorsAreOneLineWithExitOne) {
  ScratchDir dir;
  const std::string x = make_dataset(dir);
  expect_clean_error("convert " + x + " " + dir.file("o.hdf5") + " --no-such-flag", "no-such-flag");
  expect_clean_error("resample " + x + " " + dir.file("o.hdf5") + " --fs abc", "--fs");
  expect_clean_error("convert " + x, "output");
  expect_clean_error("no-such-command", "no-such-command");
}

TEST(HostileCliTest, LongAndBinaryValuesAreElidedAndEscaped) {
  ScratchDir dir;
  const std::string x = make_dataset(dir);
  const std::string huge(5000, '7');
  expect_clean_error("convert " + x + " " + dir.file("o.hdf5") + " --episodes " + huge,
                     "--episodes");
  std::ofstream(dir.file("bad.csv"), std::ios::binary) << "time,action_\xff\xfe\n0,1\n0.1,x\xff\n";
  auto r = run_command(trajcat("inspect " + dir.file("bad.csv")));
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_EQ(r.output.find('\xff'), std::string::npos) << r.output;
}

TEST(HostileCliTest, CorruptRobosuiteFileIsAnErrorNotACrash) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  ScratchDir dir;
  std::string bytes = read_file(testing::shared_data("robosuite-demos/lift/demo.hdf5"));
  for (size_t i = 118; i < 118 + 62; ++i) bytes[i] = '\xff';
  const std::string path = dir.file("lift.hdf5");
  write_file_atomic(path, bytes);
  expect_clean_error("inspect " + path + " --fs 20", "lift.hdf5");
  expect_clean_error("convert " + path + " " + dir.file("o.hdf5") + " --fs 20", "lift.hdf5");
  EXPECT_EQ(read_file(path), bytes);
}

}  // namespace
}  // namespace trajcat
