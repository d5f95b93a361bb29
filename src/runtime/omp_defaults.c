/* libtrajcat_omp_defaults.so: makes OpenMP sleep instead of spin when it waits, unless the user
 * chose otherwise. libgomp reads OMP_WAIT_POLICY and GOMP_SPINCOUNT once, in its own load-time
 * constructor, so setting them from main() is too late. This library has no dependencies and
 * every executable lists it after libgomp (cmake/OmpDefaults.cmake), which makes the dynamic
 * linker run this constructor before libgomp's (dependencies and later-listed libraries are
 * initialized first); tests/runtime checks the order with LD_DEBUG=files.
 *
 * Why: with libgomp's default (spin up to 300,000 iterations before sleeping) two threads on
 * cores that other processes also use spin against them, and a training step becomes 5-10x
 * slower than with one thread. Passive waiting costs a futex wake per parallel region instead
 * (docs/performance.md measures both). */
#include <stdlib.h>

__attribute__((constructor)) static void trajcat_omp_defaults(void) {
  if (getenv("OMP_WAIT_POLICY") == NULL && getenv("GOMP_SPINCOUNT") == NULL) {
    setenv("OMP_WAIT_POLICY", "passive", 0);
  }
}
