#include "trajcat/core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <signal.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include <spdlog/spdlog.h>

#include "trajcat/core/error.h"

namespace trajcat {
namespace {

std::string make_temp_path(const std::string& target) {
  static std::atomic<int> counter{0};
  std::filesystem::path p(target);
  std::string name = "." + p.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                     std::to_string(counter++);
  return (p.parent_path() / name).string();
}

void fsync_path(const std::string& path, bool directory) {
  int fd = ::open(path.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) {
    if (directory) return;  // best effort for the directory entry
    fail("cannot open '{}' to sync it: {}", path, std::strerror(errno));
  }
  int rc = ::fsync(fd);
  int err = errno;
  ::close(fd);
  if (rc != 0 && !directory) fail("cannot fsync '{}': {}", path, std::strerror(err));
}

/// The pid in ".<name>.tmp-<pid>-<n>", or 0 when `entry` is not a temporary of `name`.
pid_t temp_owner(const std::string& entry, const std::string& name) {
  const std::string prefix = "." + name + ".tmp-";
  if (entry.size() <= prefix.size() || entry.compare(0, prefix.size(), prefix) != 0) return 0;
  const std::string rest = entry.substr(prefix.size());
  const size_t dash = rest.find('-');
  if (dash == 0 || dash == std::string::npos || dash > 9) return 0;
  for (size_t i = 0; i < rest.size(); ++i) {
    if (i != dash && !std::isdigit(static_cast<unsigned char>(rest[i]))) return 0;
  }
  return static_cast<pid_t>(std::stol(rest.substr(0, dash)));
}

}  // namespace

int remove_stale_temporaries(const std::string& target_path) {
  namespace fs = std::filesystem;
  const fs::path target(target_path);
  const fs::path parent = target.parent_path().empty() ? fs::path(".") : target.parent_path();
  const std::string name = target.filename().string();
  std::error_code ec;
  int removed = 0;
  for (fs::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) {
    const pid_t owner = temp_owner(it->path().filename().string(), name);
    // Only a process that no longer exists cannot be writing it.
    if (owner <= 0 || owner == ::getpid() || ::kill(owner, 0) == 0 || errno != ESRCH) continue;
    std::error_code rm;
    if (fs::remove(it->path(), rm)) {
      ++removed;
      spdlog::warn(
          "removed '{}', a temporary file left by a process that died while writing "
          "'{}'",
          it->path().string(), target_path);
    }
  }
  return removed;
}

AtomicFile::AtomicFile(std::string target_path)
    : target_path_(std::move(target_path)), temp_path_(make_temp_path(target_path_)) {
  auto parent = std::filesystem::path(target_path_).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    fail("cannot write '{}': directory '{}' does not exist", target_path_, parent.string());
  }
  remove_stale_temporaries(target_path_);
}

AtomicFile::~AtomicFile() {
  if (!committed_) std::remove(temp_path_.c_str());
}

void AtomicFile::commit() {
  try {
    fsync_path(temp_path_, false);
  } catch (...) {
    std::remove(temp_path_.c_str());
    throw;
  }
  if (std::rename(temp_path_.c_str(), target_path_.c_str()) != 0) {
    int err = errno;
    std::remove(temp_path_.c_str());
    fail("cannot rename '{}' onto '{}': {}", temp_path_, target_path_, std::strerror(err));
  }
  committed_ = true;
  auto parent = std::filesystem::path(target_path_).parent_path();
  fsync_path(parent.empty() ? std::string(".") : parent.string(), true);
}

void write_file_atomic(const std::string& path, std::string_view bytes) {
  AtomicFile out(path);
  {
    std::ofstream f(out.temp_path(), std::ios::binary | std::ios::trunc);
    if (!f) fail("cannot create '{}': {}", out.temp_path(), std::strerror(errno));
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    f.flush();
    if (!f) fail("write to '{}' failed: {}", out.temp_path(), std::strerror(errno));
  }
  out.commit();
}

std::string read_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) fail("'{}' does not exist", path);
  if (std::filesystem::is_directory(path, ec)) fail("'{}' is a directory, expected a file", path);
  std::ifstream f(path, std::ios::binary);
  if (!f) fail("cannot open '{}': {}", path, std::strerror(errno));
  std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (f.bad()) fail("cannot read '{}': {}", path, std::strerror(errno));
  return bytes;
}

}  // namespace trajcat
