#include "full_binary.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "trajcat/core/message_text.h"

namespace trajcat::cli {
namespace {

constexpr const char* kFrontCommands[] = {"inspect", "convert", "resample", "--version"};

std::string full_binary_path() {
  if (const char* path = std::getenv("TRAJCAT_FULL_BINARY"); path != nullptr && *path) return path;
  std::string self(4096, '\0');
  ssize_t n = ::readlink("/proc/self/exe", self.data(), self.size() - 1);
  if (n <= 0) return "trajcat-full";  // searched on PATH by execvp
  self.resize(static_cast<size_t>(n));
  const size_t slash = self.rfind('/');
  return (slash == std::string::npos ? std::string() : self.substr(0, slash + 1)) + "trajcat-full";
}

}  // namespace

bool front_handles(int argc, char** argv) {
  if (argc < 2) return false;
  for (const char* command : kFrontCommands) {
    if (std::strcmp(argv[1], command) == 0) return true;
  }
  return false;
}

int exec_full_binary(char** argv) {
  if (std::getenv("OMP_WAIT_POLICY") == nullptr && std::getenv("GOMP_SPINCOUNT") == nullptr) {
    ::setenv("OMP_WAIT_POLICY", "passive", 0);
  }
  const std::string path = full_binary_path();
  ::execvp(path.c_str(), argv);
  const int err = errno;
  std::fprintf(stderr,
               "trajcat: error: cannot start %s, the trajcat binary with the training, codec, "
               "policy and simulator commands: %s (build the trajcat-full target)\n",
               trajcat::printable(path, 200).c_str(), std::strerror(err));
  return 1;
}

}  // namespace trajcat::cli
