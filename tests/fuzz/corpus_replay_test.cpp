// The fuzz targets (fuzz/targets.h) replayed on their seeds and on deterministic mutations of
// them (bit flips, runs of 0xFF, truncations, duplicated blocks): a fast check in the unit suite
// that what the libFuzzer runs (bench/fuzz.sh) established still holds. Any crash, sanitizer
// report or uncaught exception fails the test binary.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>

#include "fuzz/seeds.h"
#include "fuzz/targets.h"
#include "support/test_support.h"

extern "C" const char* __lsan_default_suppressions() { return "leak:libhdf5"; }

namespace trajcat::fuzz {
namespace {

std::string mutate(const std::string& seed, std::mt19937& rng) {
  std::string s = seed;
  if (s.empty()) return std::string(1, static_cast<char>(rng()));
  std::uniform_int_distribution<size_t> at(0, s.size() - 1);
  switch (rng() % 5) {
    case 0:
      for (int k = 0; k < 4; ++k) s[at(rng)] ^= static_cast<char>(1 << (rng() % 8));
      break;
    case 1: {
      const size_t from = at(rng);
      for (size_t i = from; i < std::min(s.size(), from + 1 + rng() % 64); ++i) s[i] = '\xff';
      break;
    }
    case 2:
      s.resize(at(rng));
      break;
    case 3: {
      const size_t from = at(rng), len = std::min<size_t>(s.size() - from, 1 + rng() % 256);
      s.insert(at(rng), s.substr(from, len));
      break;
    }
    default: {
      const size_t from = at(rng);
      for (size_t i = from; i < std::min(s.size(), from + 8); ++i) s[i] = static_cast<char>(rng());
      break;
    }
  }
  return s;
}

/// Inputs the fuzzers found interesting, kept in the source tree: fuzz/corpus/<target>/*.
std::vector<std::string> committed_inputs(const std::string& target) {
  std::vector<std::string> out;
  const std::filesystem::path dir =
      std::filesystem::path(TRAJCAT_SOURCE_DIR) / "fuzz" / "corpus" / target;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    std::ifstream in(e.path(), std::ios::binary);
    out.emplace_back(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  return out;
}

class CorpusReplayTest : public ::testing::TestWithParam<TargetInfo> {};

TEST_P(CorpusReplayTest, SeedsAndMutationsNeverCrash) {
  const TargetInfo& t = GetParam();
  std::vector<std::string> inputs = make_seeds(t.name, testing::shared_data_dir());
  ASSERT_FALSE(inputs.empty()) << t.name;
  for (std::string& c : committed_inputs(t.name)) inputs.push_back(std::move(c));
  std::mt19937 rng(17);
  // The isolated HDF5 reader forks per input: fewer mutations keep the suite fast.
  const int per_seed = std::string(t.name) == "hdf5" ? 40 : 300;
  size_t runs = 0;
  for (const std::string& seed : inputs) {
    t.run(reinterpret_cast<const uint8_t*>(seed.data()), seed.size());
    ++runs;
    for (int i = 0; i < per_seed; ++i) {
      const std::string m = mutate(seed, rng);
      t.run(reinterpret_cast<const uint8_t*>(m.data()), m.size());
      ++runs;
    }
  }
  std::printf("%s: %zu inputs replayed\n", t.name, runs);
}

INSTANTIATE_TEST_SUITE_P(AllReaders, CorpusReplayTest, ::testing::ValuesIn(all_targets()),
                         [](const ::testing::TestParamInfo<TargetInfo>& info) {
                           return std::string(info.param.name);
                         });

}  // namespace
}  // namespace trajcat::fuzz
