#pragma once
/// Runs a piece of work in a forked child process so that a crash inside it (a segfault in a
/// C library fed a corrupt file, an abort, an out-of-memory kill) cannot take the caller down.
///
///   std::string bytes = run_isolated([&] { return serialize(read_untrusted(path)); },
///                                    "'x.hdf5'", "libhdf5");
///
/// The child runs `work`, writes its result (or the message of the exception it threw) to a
/// pipe and leaves with _exit (no atexit handlers, no static destructors, no stdio flush).
/// The parent reads the whole pipe, then reaps the child. The pipe protocol is one status byte
/// ('V' value, 'E' trajcat::Error, 'X' any other exception), an 8-byte little-endian length
/// and that many bytes; anything else (short, oversized, trailing bytes) is an error.
///
/// Threads: fork() copies only the calling thread. Work that needs a library lock which another
/// thread of the parent could hold at that moment (libhdf5's global mutex) must be serialized
/// by the caller around the whole call (see data/hdf5_handles.h: hdf5::library_lock()).

#include <functional>
#include <string>

namespace trajcat {

/// What came back from the child, unthrown.
struct IsolatedOutcome {
  enum class Kind {
    kValue,      ///< work returned; payload is its result
    kError,      ///< work threw trajcat::Error; payload is the message
    kException,  ///< work threw another exception; payload is what()
    kSignal,     ///< the child died from signal `code` (payload empty)
    kExit,       ///< the child exited with status `code` without a valid message
    kTimeout,    ///< no complete reply within the time limit: the child was killed
    kProtocol,   ///< the child's message was malformed or too large; payload says how
  };
  Kind kind = Kind::kProtocol;
  std::string payload;
  int code = 0;
};

constexpr size_t kDefaultMaxBytes = size_t{1} << 36;

/// Forks, runs `work` in the child, returns what happened. Throws trajcat::Error only when the
/// child cannot be started (pipe/fork failure). `max_bytes` bounds the accepted result size;
/// a child that has not finished its reply after `timeout_s` seconds (0 = no limit: libhdf5
/// loops forever on some corrupt files) is killed.
IsolatedOutcome run_isolated_outcome(const std::function<std::string()>& work,
                                     size_t max_bytes = kDefaultMaxBytes, double timeout_s = 0);

/// run_isolated_outcome, with every outcome but kValue turned into a trajcat::Error:
///   kError             → the child's message as it is (it already names file and field)
///   kSignal            → "<what>: <library> crashed (signal 11, SIGSEGV) while reading it, in an
///                         isolated reader process: the file is corrupt"
///   kTimeout           → "<what>: <library> did not finish reading it within N s …"
///   kException/kExit/kProtocol → a sentence naming `what` and the detail.
std::string run_isolated(const std::function<std::string()>& work, const std::string& what,
                         const std::string& library, double timeout_s = 0);

/// The payload of a kValue outcome; every other outcome becomes the trajcat::Error that
/// run_isolated throws for it (same sentences).
std::string value_or_throw(IsolatedOutcome outcome, const std::string& what,
                           const std::string& library, double timeout_s);

/// True unless the environment sets TRAJCAT_ISOLATE=0 (debugging a reader under gdb).
bool isolation_enabled();

}  // namespace trajcat
