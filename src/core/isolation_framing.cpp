#include "isolation_framing.h"

#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <exception>
#include <utility>

#include "trajcat/core/error.h"

namespace trajcat::isolation {

bool write_all(int fd, const char* data, size_t size) {
  while (size > 0) {
    ssize_t n = ::write(fd, data, size);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    data += n;
    size -= static_cast<size_t>(n);
  }
  return true;
}

std::string frame_header(char status, uint64_t size) {
  std::string header(kHeader, '\0');
  header[0] = status;
  for (int i = 0; i < 8; ++i) header[1 + i] = static_cast<char>((size >> (8 * i)) & 0xff);
  return header;
}

uint64_t frame_size(const char* header) {
  uint64_t size = 0;
  for (int i = 0; i < 8; ++i) {
    size |= static_cast<uint64_t>(static_cast<unsigned char>(header[1 + i])) << (8 * i);
  }
  return size;
}

bool write_frame(int fd, char status, const std::string& payload) {
  const std::string header = frame_header(status, payload.size());
  return write_all(fd, header.data(), header.size()) &&
         write_all(fd, payload.data(), payload.size());
}

bool run_and_reply(int fd, const std::function<std::string()>& work) {
  char status = 'V';
  std::string payload;
  try {
    payload = work();
  } catch (const Error& e) {
    status = 'E';
    payload = e.what();
  } catch (const std::exception& e) {
    status = 'X';
    payload = e.what();
  } catch (...) {
    status = 'X';
    payload = "unknown exception";
  }
  return write_frame(fd, status, payload);
}

IsolatedOutcome outcome_of(char status, std::string payload) {
  IsolatedOutcome out;
  out.payload = std::move(payload);
  switch (status) {
    case 'V':
      out.kind = IsolatedOutcome::Kind::kValue;
      break;
    case 'E':
      out.kind = IsolatedOutcome::Kind::kError;
      break;
    case 'X':
      out.kind = IsolatedOutcome::Kind::kException;
      break;
    default:
      out.kind = IsolatedOutcome::Kind::kProtocol;
      out.payload = "the reader process sent an unknown status";
  }
  return out;
}

void reset_crash_signals() {
  for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) std::signal(sig, SIG_DFL);
}

}  // namespace trajcat::isolation
