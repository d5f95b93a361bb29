#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "fuzz/targets.h"
#include "trajcat/core/error.h"

namespace trajcat::fuzz {

const std::vector<TargetInfo>& all_targets() {
  static const std::vector<TargetInfo> targets = {{"parquet", parquet},
                                                  {"lerobot_meta", lerobot_meta},
                                                  {"hdf5", hdf5},
                                                  {"hdf5_worker", hdf5_worker},
                                                  {"zarr", zarr},
                                                  {"csv", csv},
                                                  {"checkpoint", checkpoint},
                                                  {"dataset_wire", dataset_wire}};
  return targets;
}

std::vector<std::string> split_input(const uint8_t* data, size_t size, size_t parts) {
  const std::string all(reinterpret_cast<const char*>(data), size);
  const std::string sep = kSeparator;
  std::vector<std::string> out;
  size_t start = 0;
  while (out.size() + 1 < parts) {
    size_t at = all.find(sep, start);
    if (at == std::string::npos) break;
    out.push_back(all.substr(start, at - start));
    start = at + sep.size();
  }
  out.push_back(all.substr(start));
  while (out.size() < parts) out.emplace_back();
  return out;
}

namespace {

struct Scratch {
  std::string path;
  Scratch() {
    namespace fs = std::filesystem;
    fs::path base = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    path = (base / ("trajcat-fuzz-" + std::to_string(::getpid()))).string();
    fs::create_directories(path);
  }
  ~Scratch() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

}  // namespace

const std::string& scratch_dir() {
  static Scratch scratch;
  return scratch.path;
}

void write_bytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

}  // namespace trajcat::fuzz
