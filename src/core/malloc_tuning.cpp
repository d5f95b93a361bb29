#include "trajcat/core/malloc_tuning.h"

#include <malloc.h>

#include <cstdlib>
#include <cstring>
#include <limits>

namespace trajcat {
namespace {

constexpr int kMmapThreshold = 32 << 20;
constexpr int kTrimThreshold =
    std::numeric_limits<int>::max();  // 2 GiB: a training step frees more than 128 MiB at once

bool user_tunes_malloc() {
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables != nullptr && std::strstr(tunables, "malloc") != nullptr) return true;
  return std::getenv("MALLOC_MMAP_THRESHOLD_") != nullptr ||
         std::getenv("MALLOC_TRIM_THRESHOLD_") != nullptr;
}

}  // namespace

bool tune_malloc_for_large_buffers() {
  if (user_tunes_malloc()) return false;
  return ::mallopt(M_MMAP_THRESHOLD, kMmapThreshold) == 1 &&
         ::mallopt(M_TRIM_THRESHOLD, kTrimThreshold) == 1;
}

}  // namespace trajcat
