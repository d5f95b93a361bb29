#include "support/test_support.h"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace trajcat::testing {

std::vector<double> jsonl_numbers(const std::string& path, const std::string& key) {
  std::vector<double> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) out.push_back(nlohmann::json::parse(line).at(key).get<double>());
  return out;
}

double mean_of(const std::vector<double>& v, size_t from, size_t to) {
  double s = 0;
  for (size_t i = from; i < to; ++i) s += v[i];
  return s / static_cast<double>(to - from);
}

std::string shared_data_dir() {
  fs::path p = fs::path(TRAJCAT_SOURCE_DIR).parent_path() / "shared" / "data";
  std::error_code ec;
  return fs::is_directory(p, ec) ? p.lexically_normal().string() : std::string();
}

std::string shared_data(const std::string& relative) {
  std::string root = shared_data_dir();
  return root.empty() ? std::string() : root + "/" + relative;
}

std::string fixture(const std::string& relative) {
  return std::string(TRAJCAT_SOURCE_DIR) + "/tests/data/" + relative;
}

std::string trajcat_binary() { return std::string(TRAJCAT_BINARY_DIR) + "/trajcat"; }
std::string trajcat_full_binary() { return std::string(TRAJCAT_BINARY_DIR) + "/trajcat-full"; }

ScratchDir::ScratchDir() {
  static std::atomic<int> counter{0};
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "scratch";
  for (char& c : name) {
    if (c == '/') c = '_';
  }
  fs::path p = fs::path(TRAJCAT_BINARY_DIR) / "test-scratch" /
               (name + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  fs::remove_all(p);
  fs::create_directories(p);
  path_ = p.string();
}

ScratchDir::~ScratchDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

CommandResult run_command(const std::string& command) {
  CommandResult result;
  std::string full = command + " 2>&1";
  FILE* pipe = ::popen(full.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer{};
  size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) {
    result.output.append(buffer.data(), n);
  }
  int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

}  // namespace trajcat::testing
