#pragma once
/// A long-lived child process that runs many requests, each as isolated from the caller as
/// run_isolated (core/isolated_call.h) makes one: a crash, abort or endless loop inside the work
/// kills only the child, and the caller gets an IsolatedOutcome saying so.
///
///   IsolatedWorker worker([](const std::string& path) { return serialize(read(path)); });
///   IsolatedOutcome r = worker.call("a.hdf5", /*timeout_s=*/10);
///
/// Where run_isolated forks once per call (tens of milliseconds on a large or sanitized
/// process), the worker forks once and is reused; after an outcome that leaves it dead or in an
/// unknown state (kSignal, kExit, kTimeout, kProtocol) it is discarded and the next call forks a
/// new one. Requests that completed (kValue, kError, kException) share the child's memory with
/// the requests before them, so work that can leave a library in a bad state without crashing
/// should prefer run_isolated; the fuzz harness (fuzz/targets/hdf5_target.cpp) uses the worker
/// to reach millions of executions. Same framing as run_isolated: the reply is one status byte,
/// an 8-byte little-endian length and that many bytes; requests are framed the same way.
///
/// Not thread-safe: one call at a time per worker.

#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <string>

#include "trajcat/core/isolated_call.h"

namespace trajcat {

class IsolatedWorker {
 public:
  using Work = std::function<std::string(const std::string& request)>;

  /// The child is started on the first call. `max_bytes` bounds each accepted reply.
  explicit IsolatedWorker(Work work, size_t max_bytes = kDefaultMaxBytes);
  ~IsolatedWorker();  ///< closes the pipes, kills and reaps the child
  IsolatedWorker(const IsolatedWorker&) = delete;
  IsolatedWorker& operator=(const IsolatedWorker&) = delete;

  /// Runs work(request) in the child; a reply not complete after `timeout_s` seconds (0 = no
  /// limit) kills the child (kTimeout). Throws trajcat::Error only when no child can be started
  /// (pipe or fork failure).
  IsolatedOutcome call(const std::string& request, double timeout_s = 0);

  /// Children started so far (1 + the number of replacements after a failed call).
  int64_t children_started() const { return started_; }

 private:
  void start();
  void stop();  ///< kills (if alive) and reaps the child, closes both pipes
  [[noreturn]] void serve(int request_fd, int reply_fd);

  Work work_;
  size_t max_bytes_;
  pid_t pid_ = -1;
  int request_fd_ = -1;  ///< parent writes requests here
  int reply_fd_ = -1;    ///< parent reads replies here
  int64_t started_ = 0;
};

}  // namespace trajcat
