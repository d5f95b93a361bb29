// The trajcat binary makes OpenMP wait passively unless the user chose a policy
// (src/runtime/omp_defaults.c): its environment hook must run before libgomp reads the
// environment, i.e. the dynamic linker must initialize libtrajcat_omp_defaults first.
#include <gtest/gtest.h>

#include <string>

#include "test_support.h"

namespace trajcat {
namespace {

/// Position of the "calling init" line of the first object whose path contains `name`.
size_t init_position(const std::string& trace, const std::string& name) {
  size_t pos = 0;
  while ((pos = trace.find("calling init: ", pos)) != std::string::npos) {
    const size_t end = trace.find('\n', pos);
    if (trace.substr(pos, end - pos).find(name) != std::string::npos) return pos;
    pos = end;
  }
  return std::string::npos;
}

TEST(OmpDefaultsCli, EnvironmentHookRunsBeforeLibgompReadsTheEnvironment) {
  CommandResult r = run_command("env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT LD_DEBUG=files " +
                                trajcat_binary() + " --version");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const size_t hook = init_position(r.output, "libtrajcat_omp_defaults");
  const size_t gomp = init_position(r.output, "libgomp");
  ASSERT_NE(hook, std::string::npos) << r.output;
  if (gomp == std::string::npos) GTEST_SKIP() << "this build does not load libgomp";
  EXPECT_LT(hook, gomp) << r.output;
}

}  // namespace
}  // namespace trajcat
