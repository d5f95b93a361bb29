#pragma once
/// Helpers shared by the test suites: where the shared data and fixtures are, scratch
/// directories, and the skip macro for tests that need ../shared/data.

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "trajcat/core/error.h"

namespace trajcat::testing {

/// The number `key` of every line of a JSON-lines file (a training run's metrics), in order.
std::vector<double> jsonl_numbers(const std::string& path, const std::string& key);
/// The mean of v[from, to).
double mean_of(const std::vector<double>& v, size_t from, size_t to);

/// ../shared/data beside the project root, or "" when it is absent.
std::string shared_data_dir();
/// Path under ../shared/data ("" when the shared data is absent).
std::string shared_data(const std::string& relative);
/// tests/data in the source tree.
std::string fixture(const std::string& relative);
/// Path of the built trajcat binary.
std::string trajcat_binary();
/// The build's trajcat-full (every command; `trajcat` hands it all but the data commands).
std::string trajcat_full_binary();

/// The message of the trajcat::Error that f() throws, or "" when it throws none (any other
/// exception propagates and fails the test).
template <typename F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const ::trajcat::Error& e) {
    return e.what();
  }
  return "";
}

/// A fresh empty directory under the build tree, removed when the object dies.
class ScratchDir {
 public:
  ScratchDir();
  ~ScratchDir();
  ScratchDir(const ScratchDir&) = delete;
  ScratchDir& operator=(const ScratchDir&) = delete;
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

/// Result of running a shell command: exit status and combined stdout+stderr.
struct CommandResult {
  int exit_code = -1;
  std::string output;
};
CommandResult run_command(const std::string& command);

}  // namespace trajcat::testing

/// Skips the current test when ../shared/data is absent.
#define TRAJCAT_REQUIRE_SHARED_DATA()                                              \
  do {                                                                             \
    if (::trajcat::testing::shared_data_dir().empty()) {                           \
      GTEST_SKIP() << "../shared/data is absent beside the project root; skipped"; \
    }                                                                              \
  } while (false)
