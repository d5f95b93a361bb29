#include "trajcat/core/isolated_worker.h"

#include <fcntl.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <exception>
#include <utility>

#include "isolation_framing.h"
#include "trajcat/core/error.h"

namespace trajcat {
namespace {

using Clock = std::chrono::steady_clock;
using isolation::kHeader;

enum class ReadEnd { kComplete, kClosed, kTimeout, kFailed };

/// Reads exactly `size` bytes into `out` (appended) before `deadline` (none when unlimited).
ReadEnd read_exact(int fd, size_t size, std::string& out, bool limited,
                   Clock::time_point deadline) {
  const size_t target = out.size() + size;
  char buffer[1 << 16];
  while (out.size() < target) {
    if (limited) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) return ReadEnd::kTimeout;
      pollfd p{fd, POLLIN, 0};
      const int ready = ::poll(&p, 1, static_cast<int>(std::min<int64_t>(left, 1 << 30)));
      if (ready < 0 && errno == EINTR) continue;
      if (ready < 0) return ReadEnd::kFailed;
      if (ready == 0) return ReadEnd::kTimeout;
    }
    const size_t want = std::min(sizeof(buffer), target - out.size());
    const ssize_t n = ::read(fd, buffer, want);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return ReadEnd::kFailed;
    if (n == 0) return ReadEnd::kClosed;
    out.append(buffer, static_cast<size_t>(n));
  }
  return ReadEnd::kComplete;
}

/// Child side: the request frame on `fd`, blocking; false at EOF or on a malformed frame.
bool read_request(int fd, std::string& request) {
  std::string header;
  if (read_exact(fd, kHeader, header, false, {}) != ReadEnd::kComplete) return false;
  request.clear();
  return read_exact(fd, isolation::frame_size(header.data()), request, false, {}) ==
         ReadEnd::kComplete;
}

}  // namespace

IsolatedWorker::IsolatedWorker(Work work, size_t max_bytes)
    : work_(std::move(work)), max_bytes_(max_bytes) {}

IsolatedWorker::~IsolatedWorker() { stop(); }

void IsolatedWorker::start() {
  int requests[2], replies[2];
  if (::pipe(requests) != 0)
    fail("cannot create a pipe for a reader process: {}", std::strerror(errno));
  if (::pipe(replies) != 0) {
    const int err = errno;
    ::close(requests[0]);
    ::close(requests[1]);
    fail("cannot create a pipe for a reader process: {}", std::strerror(err));
  }
  ::fcntl(replies[0], F_SETPIPE_SZ, 1 << 20);
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    for (int fd : {requests[0], requests[1], replies[0], replies[1]}) ::close(fd);
    fail("cannot fork a reader process: {}", std::strerror(err));
  }
  if (pid == 0) {
    ::close(requests[1]);
    ::close(replies[0]);
    isolation::reset_crash_signals();
    serve(requests[0], replies[1]);
  }
  ::close(requests[0]);
  ::close(replies[1]);
  pid_ = pid;
  request_fd_ = requests[1];
  reply_fd_ = replies[0];
  ++started_;
}

void IsolatedWorker::serve(int request_fd, int reply_fd) {
  std::string request;
  while (read_request(request_fd, request)) {
    if (!isolation::run_and_reply(reply_fd, [&] { return work_(request); })) ::_exit(3);
  }
  ::_exit(0);
}

void IsolatedWorker::stop() {
  if (request_fd_ >= 0) ::close(request_fd_);
  if (reply_fd_ >= 0) ::close(reply_fd_);
  request_fd_ = reply_fd_ = -1;
  if (pid_ > 0) {
    ::kill(pid_, SIGKILL);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
  }
  pid_ = -1;
}

IsolatedOutcome IsolatedWorker::call(const std::string& request, double timeout_s) {
  if (pid_ <= 0) start();
  const bool limited = timeout_s > 0;
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(timeout_s));
  // SIGPIPE from a child that died before reading the request must not kill the caller:
  // blocked in this thread for the write, and a pending one is consumed (other threads and the
  // process-wide disposition are left alone).
  sigset_t pipe_signal, previous;
  sigemptyset(&pipe_signal);
  sigaddset(&pipe_signal, SIGPIPE);
  ::pthread_sigmask(SIG_BLOCK, &pipe_signal, &previous);
  const bool sent = isolation::write_frame(request_fd_, 'R', request);
  if (!sent) {
    const timespec no_wait{0, 0};
    ::sigtimedwait(&pipe_signal, nullptr, &no_wait);
  }
  ::pthread_sigmask(SIG_SETMASK, &previous, nullptr);

  std::string reply;
  ReadEnd end = sent ? read_exact(reply_fd_, kHeader, reply, limited, deadline) : ReadEnd::kClosed;
  if (end == ReadEnd::kComplete) {
    const uint64_t size = isolation::frame_size(reply.data());
    if (size > max_bytes_) {
      stop();
      IsolatedOutcome out;
      out.payload = "the reader process sent more than " + std::to_string(max_bytes_) + " bytes";
      return out;  // kProtocol
    }
    end = read_exact(reply_fd_, size, reply, limited, deadline);
    if (end == ReadEnd::kComplete) return isolation::outcome_of(reply[0], reply.substr(kHeader));
  }
  // The child is dead, hung or out of step: find out which, then discard it.
  IsolatedOutcome out;
  if (end == ReadEnd::kTimeout) {
    out.kind = IsolatedOutcome::Kind::kTimeout;
    out.code = static_cast<int>(timeout_s);
    stop();
    return out;
  }
  ::close(request_fd_);
  ::close(reply_fd_);
  request_fd_ = reply_fd_ = -1;
  if (end == ReadEnd::kFailed) ::kill(pid_, SIGKILL);  // alive but unreadable: stop it
  int status = 0;
  while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
  }
  pid_ = -1;
  if (WIFSIGNALED(status)) {
    out.kind = IsolatedOutcome::Kind::kSignal;
    out.code = WTERMSIG(status);
  } else {
    out.kind = IsolatedOutcome::Kind::kExit;
    out.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  return out;
}

}  // namespace trajcat
