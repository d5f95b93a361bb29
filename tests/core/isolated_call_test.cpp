#include "trajcat/core/isolated_call.h"

#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <string>

#include "trajcat/core/error.h"

namespace trajcat {
namespace {

using Kind = IsolatedOutcome::Kind;

TEST(IsolatedCallTest, ReturnsTheChildsValue) {
  std::string big(3 << 20, 'x');  // larger than a pipe buffer
  big[12345] = '\0';
  IsolatedOutcome r = run_isolated_outcome([&] { return big; });
  EXPECT_EQ(r.kind, Kind::kValue);
  EXPECT_EQ(r.payload, big);
}

TEST(IsolatedCallTest, CarriesTrajcatErrorsUnchanged) {
  try {
    run_isolated([]() -> std::string { fail("'f.hdf5' /data: no demos"); }, "'f.hdf5'", "lib");
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "'f.hdf5' /data: no demos");
  }
}

TEST(IsolatedCallTest, OtherExceptionsBecomeErrorsNamingTheFile) {
  try {
    run_isolated([]() -> std::string { throw std::runtime_error("boom"); }, "'f.hdf5'", "lib");
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'f.hdf5'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("boom"), std::string::npos) << e.what();
  }
}

TEST(IsolatedCallTest, ASegfaultInTheChildIsAnErrorInTheParent) {
  IsolatedOutcome r = run_isolated_outcome([]() -> std::string {
    std::raise(SIGSEGV);
    return "";
  });
  EXPECT_EQ(r.kind, Kind::kSignal);
  EXPECT_EQ(r.code, SIGSEGV);
  try {
    run_isolated(
        []() -> std::string {
          std::raise(SIGSEGV);
          return "";
        },
        "'bad.hdf5'", "libhdf5");
    FAIL() << "no exception";
  } catch (const Error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("'bad.hdf5'"), std::string::npos) << m;
    EXPECT_NE(m.find("libhdf5 crashed"), std::string::npos) << m;
    EXPECT_NE(m.find("SIGSEGV"), std::string::npos) << m;
  }
}

TEST(IsolatedCallTest, AnAbortOrExitWithoutResultIsReported) {
  IsolatedOutcome r = run_isolated_outcome([]() -> std::string { std::abort(); });
  EXPECT_EQ(r.kind, Kind::kSignal);
  EXPECT_EQ(r.code, SIGABRT);
  r = run_isolated_outcome([]() -> std::string { std::_Exit(7); });
  EXPECT_EQ(r.kind, Kind::kExit);
  EXPECT_EQ(r.code, 7);
}

TEST(IsolatedCallTest, RefusesAResultLargerThanTheLimit) {
  IsolatedOutcome r = run_isolated_outcome([] { return std::string(1 << 20, 'y'); }, 1000);
  EXPECT_EQ(r.kind, Kind::kProtocol);
}

}  // namespace
}  // namespace trajcat
