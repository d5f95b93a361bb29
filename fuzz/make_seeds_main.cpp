// trajcat_fuzz_seeds OUT_DIR [SHARED_DATA]: writes OUT_DIR/<target>/seed-<n> for every fuzz
// target (fuzz/seeds.h), the starting corpus bench/fuzz.sh gives libFuzzer.
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "fuzz/seeds.h"
#include "fuzz/targets.h"

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR [SHARED_DATA]\n", argv[0]);
    return 1;
  }
  const std::string shared = argc > 2 ? argv[2] : "";
  for (const auto& t : trajcat::fuzz::all_targets()) {
    const std::string dir = std::string(argv[1]) + "/" + t.name;
    std::filesystem::create_directories(dir);
    int n = 0;
    for (const std::string& seed : trajcat::fuzz::make_seeds(t.name, shared)) {
      std::ofstream(dir + "/seed-" + std::to_string(n++), std::ios::binary) << seed;
    }
    std::printf("%s: %d seeds\n", t.name, n);
  }
  return 0;
}
