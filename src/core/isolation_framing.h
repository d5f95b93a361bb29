#pragma once
// Internal to core: the framing shared by run_isolated (isolated_call.cpp) and IsolatedWorker
// (isolated_worker.cpp). A frame is one status byte, an 8-byte little-endian length and that
// many bytes.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include "trajcat/core/isolated_call.h"

namespace trajcat::isolation {

constexpr size_t kHeader = 9;  // status byte + 8-byte length

/// Writes all bytes, retrying on EINTR; false when the other end is gone.
bool write_all(int fd, const char* data, size_t size);
/// The 9-byte header of a frame of `size` payload bytes.
std::string frame_header(char status, uint64_t size);
/// The payload length stored in a header (the first kHeader bytes of `header`).
uint64_t frame_size(const char* header);
/// The outcome a complete frame stands for: 'V' value, 'E' trajcat::Error, 'X' another
/// exception (payload kept), anything else kProtocol.
IsolatedOutcome outcome_of(char status, std::string payload);
/// Writes one frame; false when the other end is gone.
bool write_frame(int fd, char status, const std::string& payload);
/// Child side: runs `work` and writes its frame — 'V' and the result, 'E' and a trajcat::Error's
/// message, 'X' and any other exception's what(). False when the other end is gone.
bool run_and_reply(int fd, const std::function<std::string()>& work);
/// In a freshly forked child: SIGSEGV, SIGBUS, SIGFPE, SIGILL and SIGABRT back to their default
/// action, so a crash of the library the child exists for ends it with that signal (what the
/// parent reports) instead of running handlers inherited from the parent (a crash reporter,
/// a sanitizer or fuzzer that would report it as the parent's crash).
void reset_crash_signals();

}  // namespace trajcat::isolation
