#include "trajcat/core/isolated_worker.h"

#include <gtest/gtest.h>

#include <unistd.h>

#include <csignal>
#include <cstdlib>
#include <string>

#include "trajcat/core/error.h"

namespace trajcat {
namespace {

using Kind = IsolatedOutcome::Kind;

/// A request language for the tests: "echo:<x>", "pid", "error", "throw", "crash", "abort",
/// "hang", "exit".
std::string serve(const std::string& request) {
  if (request.rfind("echo:", 0) == 0) return request.substr(5);
  if (request == "pid") return std::to_string(::getpid());
  if (request == "error") fail("'f.hdf5' /data: no demos");
  if (request == "throw") throw std::runtime_error("boom");
  if (request == "crash") std::raise(SIGSEGV);
  if (request == "abort") std::abort();
  if (request == "hang") ::pause();
  if (request == "exit") ::_exit(7);
  return "?";
}

TEST(IsolatedWorkerTest, OneChildServesManyRequests) {
  IsolatedWorker worker(serve);
  std::string big(3 << 20, 'y');  // larger than the pipe buffer, both ways
  IsolatedOutcome r = worker.call("echo:" + big);
  EXPECT_EQ(r.kind, Kind::kValue);
  EXPECT_EQ(r.payload, big);
  const std::string pid = worker.call("pid").payload;
  for (int i = 0; i < 50; ++i) {
    EXPECT_EQ(worker.call("echo:" + std::to_string(i)).payload, std::to_string(i));
  }
  EXPECT_EQ(worker.call("pid").payload, pid);
  EXPECT_NE(pid, std::to_string(::getpid()));
  EXPECT_EQ(worker.children_started(), 1);
}

TEST(IsolatedWorkerTest, ErrorsAndExceptionsKeepTheChild) {
  IsolatedWorker worker(serve);
  const std::string pid = worker.call("pid").payload;
  IsolatedOutcome e = worker.call("error");
  EXPECT_EQ(e.kind, Kind::kError);
  EXPECT_EQ(e.payload, "'f.hdf5' /data: no demos");
  IsolatedOutcome x = worker.call("throw");
  EXPECT_EQ(x.kind, Kind::kException);
  EXPECT_EQ(x.payload, "boom");
  EXPECT_EQ(worker.call("pid").payload, pid);
}

TEST(IsolatedWorkerTest, ACrashIsReportedAndTheNextCallGetsANewChild) {
  IsolatedWorker worker(serve);
  const std::string first = worker.call("pid").payload;
  IsolatedOutcome r = worker.call("crash");
  EXPECT_EQ(r.kind, Kind::kSignal);
  EXPECT_EQ(r.code, SIGSEGV);
  EXPECT_EQ(worker.call("abort").kind, Kind::kSignal);
  IsolatedOutcome exited = worker.call("exit");
  EXPECT_EQ(exited.kind, Kind::kExit);
  EXPECT_EQ(exited.code, 7);
  const std::string next = worker.call("pid").payload;
  EXPECT_NE(next, first);
  EXPECT_EQ(worker.children_started(), 4);
  EXPECT_EQ(worker.call("echo:ok").payload, "ok");
}

TEST(IsolatedWorkerTest, AChildKilledBetweenCallsIsReportedWithoutSigpipe) {
  IsolatedWorker worker(serve);
  const pid_t child = std::stoi(worker.call("pid").payload);
  ASSERT_EQ(::kill(child, SIGKILL), 0);
  ::usleep(100000);  // dead, not yet reaped: the request's write meets a closed pipe
  IsolatedOutcome r = worker.call("echo:" + std::string(1 << 20, 'z'));
  EXPECT_EQ(r.kind, Kind::kSignal);
  EXPECT_EQ(r.code, SIGKILL);
  EXPECT_EQ(worker.call("echo:alive").payload, "alive");
}

TEST(IsolatedWorkerTest, AHungChildIsKilledAfterTheTimeout) {
  IsolatedWorker worker(serve);
  IsolatedOutcome r = worker.call("hang", 0.2);
  EXPECT_EQ(r.kind, Kind::kTimeout);
  EXPECT_EQ(worker.call("echo:after", 5).payload, "after");
  EXPECT_EQ(worker.children_started(), 2);
}

TEST(IsolatedWorkerTest, OutcomesBecomeTheSameErrorsAsRunIsolated) {
  IsolatedWorker worker(serve);
  try {
    value_or_throw(worker.call("crash"), "'f.hdf5'", "libhdf5", 0);
    FAIL() << "no exception";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("'f.hdf5': libhdf5 crashed (signal 11"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace trajcat
