#include "trajcat/core/internal_assert.h"

#include <cstdio>
#include <cstdlib>

namespace trajcat {

void internal_assert_failed(const char* condition, const char* file, int line) {
  std::fprintf(stderr, "trajcat: internal error: assertion '%s' failed at %s:%d\n", condition, file,
               line);
  std::fflush(stderr);
  std::abort();
}

}  // namespace trajcat
