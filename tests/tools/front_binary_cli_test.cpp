// `trajcat` is a small front that answers --version, inspect, convert and resample without
// libtorch or MuJoCo and executes trajcat-full for every other command (full_binary.h).
#include <gtest/gtest.h>

#include <string>

#include "support/test_support.h"

namespace trajcat {
namespace {

using testing::CommandResult;
using testing::run_command;
using testing::trajcat_binary;

/// The shared libraries the dynamic linker loads for `args` (LD_DEBUG=files "file=" lines).
std::string loaded_libraries(const std::string& args) {
  CommandResult r = run_command("LD_DEBUG=files " + trajcat_binary() + " " + args +
                                " 2>&1 >/dev/null | grep 'file=' || true");
  return r.output;
}

TEST(FrontBinaryCli, DataCommandsNeedNeitherLibtorchNorMujoco) {
  const std::string version = loaded_libraries("--version");
  EXPECT_NE(version.find("libhdf5"), std::string::npos) << version;
  EXPECT_EQ(version.find("libtorch"), std::string::npos) << version;
  EXPECT_EQ(version.find("libmujoco"), std::string::npos) << version;
  // Answered without the full binary at all.
  CommandResult r = run_command("TRAJCAT_FULL_BINARY=/nonexistent/trajcat-full " +
                                trajcat_binary() + " --version 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("trajcat 0.1.0"), std::string::npos) << r.output;
  r = run_command("TRAJCAT_FULL_BINARY=/nonexistent/trajcat-full " + trajcat_binary() +
                  " inspect " + testing::shared_data("robosuite-demos/lift/demo.hdf5") + " 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(FrontBinaryCli, OtherCommandsRunInTheFullBinaryWithTheSameArguments) {
  CommandResult r = run_command(trajcat_binary() + " --help 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("train-tokenizer"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("inspect"), std::string::npos) << r.output;
  r = run_command(trajcat_binary() + " sim tasks 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  r = run_command(trajcat_binary() + " no-such-command 2>&1");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("unknown command 'no-such-command'"), std::string::npos) << r.output;
}

TEST(FrontBinaryCli, AMissingFullBinaryIsOneClearError) {
  CommandResult r = run_command("TRAJCAT_FULL_BINARY=/nonexistent/trajcat-full " +
                                trajcat_binary() + " sim tasks 2>&1");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("trajcat: error: cannot start /nonexistent/trajcat-full"),
            std::string::npos)
      << r.output;
}

}  // namespace
}  // namespace trajcat
