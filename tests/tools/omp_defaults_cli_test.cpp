// trajcat-full makes OpenMP wait passively unless the user chose a policy
// (src/runtime/omp_defaults.c): with neither OMP_WAIT_POLICY nor GOMP_SPINCOUNT set it sets the
// variable and re-executes itself before main, so libgomp (initialized before any of trajcat's
// code) reads it; with a policy set it starts once. The `trajcat` front sets the same default
// before it executes trajcat-full, which then starts once.
#include <gtest/gtest.h>

#include <string>

#include "support/test_support.h"

namespace trajcat {
namespace {

using testing::CommandResult;
using testing::run_command;
using testing::trajcat_binary;
using testing::trajcat_full_binary;

/// How often the dynamic linker initialized libtrajcat_omp_defaults: once per program load, so
/// 2 when the program re-executed itself (exec keeps the pid; LD_DEBUG=files logs both loads).
int program_starts(const std::string& env, const std::string& command) {
  CommandResult r = run_command("env " + env + " LD_DEBUG=files " + command + " 2>&1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  int starts = 0;
  const std::string init = "calling init: ";
  for (size_t pos = 0; (pos = r.output.find(init, pos)) != std::string::npos; ++pos) {
    const size_t end = r.output.find('\n', pos);
    if (r.output.substr(pos, end - pos).find("libtrajcat_omp_defaults") == std::string::npos) {
      continue;
    }
    ++starts;
  }
  return starts;
}

TEST(OmpDefaultsCli, UnsetPolicyIsSetToPassiveBeforeLibgompStarts) {
  EXPECT_EQ(
      program_starts("-u OMP_WAIT_POLICY -u GOMP_SPINCOUNT", trajcat_full_binary() + " --version"),
      2);
}

TEST(OmpDefaultsCli, TheUsersPolicyIsKept) {
  const std::string full = trajcat_full_binary() + " --version";
  EXPECT_EQ(program_starts("-u GOMP_SPINCOUNT OMP_WAIT_POLICY=active", full), 1);
  EXPECT_EQ(program_starts("-u OMP_WAIT_POLICY GOMP_SPINCOUNT=1000", full), 1);
}

TEST(OmpDefaultsCli, TheFrontSetsThePolicySoTheFullBinaryStartsOnce) {
  EXPECT_EQ(program_starts("-u OMP_WAIT_POLICY -u GOMP_SPINCOUNT", trajcat_binary() + " --help"),
            1);
  CommandResult r = run_command("env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT " + trajcat_binary() +
                                " --help >/dev/null && echo ok");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

}  // namespace
}  // namespace trajcat
