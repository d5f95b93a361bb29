#include "trajcat/core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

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

}  // namespace

AtomicFile::AtomicFile(std::string target_path)
    : target_path_(std::move(target_path)), temp_path_(make_temp_path(target_path_)) {
  auto parent = std::filesystem::path(target_path_).parent_path();
  if (!parent.empty() && !std::filesystem::is_directory(parent)) {
    fail("cannot write '{}': directory '{}' does not exist", target_path_, parent.string());
  }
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
