#pragma once
/// trajcat's single exception type. Every failure the user can cause (bad path, corrupt file,
/// wrong dimension, NaN, impossible rate) is reported as a trajcat::Error whose message names
/// what and where (file, episode, field, expected vs got). The CLI prints it on one line and
/// exits non-zero; library code never aborts the process.

#include <stdexcept>
#include <string>

#include <fmt/format.h>

namespace trajcat {

class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

/// Throws trajcat::Error with a fmt-formatted message.
template <typename... Args>
[[noreturn]] void fail(fmt::format_string<Args...> format, Args&&... args) {
  throw Error(fmt::format(format, std::forward<Args>(args)...));
}

/// Throws trajcat::Error(fmt::format(...)) when `condition` is false.
#define TRAJCAT_CHECK(condition, ...) \
  do {                                \
    if (!(condition)) {               \
      ::trajcat::fail(__VA_ARGS__);   \
    }                                 \
  } while (false)

}  // namespace trajcat
