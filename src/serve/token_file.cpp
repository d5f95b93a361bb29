#include "trajcat/serve/token_file.h"

#include "trajcat/core/atomic_file.h"

#include "trajcat/core/error.h"

namespace trajcat::serve {

std::string read_token_file(const std::string& path) {
  const std::string text = read_file(path);
  const std::string line = text.substr(0, text.find('\n'));
  const size_t first = line.find_first_not_of(" \t\r");
  const size_t last = line.find_last_not_of(" \t\r");
  TRAJCAT_CHECK(first != std::string::npos, "--token-file {}: the first line is empty", path);
  return line.substr(first, last - first + 1);
}

}  // namespace trajcat::serve
