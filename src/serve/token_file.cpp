#include "trajcat/serve/token_file.h"

#include <fstream>

#include "trajcat/core/error.h"

namespace trajcat::serve {

std::string read_token_file(const std::string& path) {
  std::ifstream in(path);
  TRAJCAT_CHECK(in.good(), "--token-file {}: cannot read the file", path);
  std::string line;
  std::getline(in, line);
  const size_t first = line.find_first_not_of(" \t\r");
  const size_t last = line.find_last_not_of(" \t\r");
  TRAJCAT_CHECK(first != std::string::npos, "--token-file {}: the first line is empty", path);
  return line.substr(first, last - first + 1);
}

}  // namespace trajcat::serve
