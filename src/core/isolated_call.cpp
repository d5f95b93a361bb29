#include "trajcat/core/isolated_call.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <vector>

#include "isolation_framing.h"
#include "trajcat/core/error.h"

namespace trajcat {
namespace {

using isolation::kHeader;

/// Child side: runs the work, sends the framed message, never returns.
[[noreturn]] void child_main(int fd, const std::function<std::string()>& work) {
  const bool ok = isolation::run_and_reply(fd, work);
  ::close(fd);
  ::_exit(ok ? 0 : 3);
}

enum class ReadEnd { kComplete, kTooLarge, kTimeout, kFailed };

/// Parent side: reads until EOF (the child closes its end by exiting), at most max_bytes of
/// payload, for at most timeout_s seconds (0 = no limit).
ReadEnd read_all(int fd, std::string& out, size_t max_bytes, double timeout_s) {
  using Clock = std::chrono::steady_clock;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(timeout_s));
  constexpr size_t kChunk = size_t{1} << 20;
  std::unique_ptr<char[]> buffer(new char[kChunk]);  // not zero-filled: it is only written into
  while (true) {
    if (timeout_s > 0) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now());
      if (left.count() <= 0) return ReadEnd::kTimeout;
      pollfd p{fd, POLLIN, 0};
      int ready = ::poll(&p, 1, static_cast<int>(std::min<int64_t>(left.count(), 1 << 30)));
      if (ready < 0 && errno == EINTR) continue;
      if (ready < 0) return ReadEnd::kFailed;
      if (ready == 0) return ReadEnd::kTimeout;
    }
    ssize_t n = ::read(fd, buffer.get(), kChunk);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return ReadEnd::kFailed;
    if (n == 0) return ReadEnd::kComplete;
    if (out.size() + static_cast<size_t>(n) > max_bytes + kHeader) return ReadEnd::kTooLarge;
    out.append(buffer.get(), static_cast<size_t>(n));
  }
}

int reap(pid_t pid) {
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return status;
}

IsolatedOutcome decode(const std::string& bytes, int status) {
  IsolatedOutcome out;
  if (WIFSIGNALED(status)) {
    out.kind = IsolatedOutcome::Kind::kSignal;
    out.code = WTERMSIG(status);
    return out;
  }
  const int exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (bytes.size() < kHeader || exit_code != 0) {
    out.kind = IsolatedOutcome::Kind::kExit;
    out.code = exit_code;
    return out;
  }
  const uint64_t size = isolation::frame_size(bytes.data());
  if (size != bytes.size() - kHeader) {
    out.kind = IsolatedOutcome::Kind::kProtocol;
    out.payload = "the reader process sent a message of the wrong length";
    return out;
  }
  return isolation::outcome_of(bytes[0], bytes.substr(kHeader));
}

}  // namespace

bool isolation_enabled() {
  const char* value = std::getenv("TRAJCAT_ISOLATE");
  return value == nullptr || std::strcmp(value, "0") != 0;
}

IsolatedOutcome run_isolated_outcome(const std::function<std::string()>& work, size_t max_bytes,
                                     double timeout_s) {
  int fds[2];
  if (::pipe(fds) != 0)
    fail("cannot create a pipe for an isolated reader: {}", std::strerror(errno));
  // A large pipe buffer: with the default 64 KiB a reply of megabytes takes one context
  // switch per 64 KiB, which costs milliseconds each on a loaded machine.
  ::fcntl(fds[0], F_SETPIPE_SZ, 1 << 20);
  pid_t pid = ::fork();
  if (pid < 0) {
    int err = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    fail("cannot fork an isolated reader process: {}", std::strerror(err));
  }
  if (pid == 0) {
    ::close(fds[0]);
    isolation::reset_crash_signals();
    child_main(fds[1], work);
  }
  ::close(fds[1]);
  std::string bytes;
  const ReadEnd end = read_all(fds[0], bytes, max_bytes, timeout_s);
  ::close(fds[0]);
  if (end != ReadEnd::kComplete) ::kill(pid, SIGKILL);
  int status = reap(pid);
  if (status < 0) fail("cannot wait for the isolated reader process: {}", std::strerror(errno));
  if (end == ReadEnd::kComplete) return decode(bytes, status);
  IsolatedOutcome out;  // killed by us (or by SIGPIPE when we stopped reading)
  out.kind =
      end == ReadEnd::kTimeout ? IsolatedOutcome::Kind::kTimeout : IsolatedOutcome::Kind::kProtocol;
  out.code = static_cast<int>(timeout_s);
  out.payload = end == ReadEnd::kTooLarge
                    ? "the reader process sent more than " + std::to_string(max_bytes) + " bytes"
                : end == ReadEnd::kTimeout ? ""
                                           : "reading the reader process's reply failed";
  return out;
}

std::string run_isolated(const std::function<std::string()>& work, const std::string& what,
                         const std::string& library, double timeout_s) {
  return value_or_throw(run_isolated_outcome(work, kDefaultMaxBytes, timeout_s), what, library,
                        timeout_s);
}

std::string value_or_throw(IsolatedOutcome r, const std::string& what, const std::string& library,
                           double timeout_s) {
  switch (r.kind) {
    case IsolatedOutcome::Kind::kValue:
      return std::move(r.payload);
    case IsolatedOutcome::Kind::kError:
      throw Error(r.payload);
    case IsolatedOutcome::Kind::kException:
      fail("{}: reading it failed: {}", what, r.payload);
    case IsolatedOutcome::Kind::kSignal: {
      const char* name = sigabbrev_np(r.code);
      if (r.code == SIGKILL) {
        fail(
            "{}: the isolated reader process was killed (signal 9, SIGKILL) while reading it: "
            "out of memory? (corrupt dimensions or a file too large)",
            what);
      }
      fail(
          "{}: {} crashed (signal {}, SIG{}) while reading it, in an isolated reader process: "
          "the file is corrupt",
          what, library, r.code, name ? name : "?");
    }
    case IsolatedOutcome::Kind::kExit:
      fail(
          "{}: the isolated reader process exited with status {} without a result ({} "
          "aborted?): the file is corrupt",
          what, r.code, library);
    case IsolatedOutcome::Kind::kTimeout:
      fail(
          "{}: {} did not finish reading it within {:g} s, in an isolated reader process "
          "(stopped): "
          "the file is corrupt (a loop in its structures) or far too large",
          what, library, timeout_s);
    case IsolatedOutcome::Kind::kProtocol:
      break;
  }
  fail("{}: {}", what, r.payload);
}

}  // namespace trajcat
