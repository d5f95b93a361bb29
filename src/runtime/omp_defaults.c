/* libtrajcat_omp_defaults.so: makes OpenMP sleep instead of spin when it waits, unless the user
 * chose otherwise (OMP_WAIT_POLICY or GOMP_SPINCOUNT set).
 *
 * libgomp reads OMP_WAIT_POLICY and GOMP_SPINCOUNT once, in its own load-time constructor, so
 * setting them from main() is too late, and so is this constructor: in the trajcat binaries
 * libgomp (a dependency of libtorch and OpenBLAS) is initialized first whatever the link order
 * (checked with LD_DEBUG=files). When neither variable is set, this constructor therefore sets
 * OMP_WAIT_POLICY=passive and re-executes the program (/proc/self/exe, same arguments) before
 * main runs; the new process finds the variable set and goes on. If the exec fails, the program
 * continues with libgomp's defaults. Cost: one more program load at start-up.
 *
 * Why: with libgomp's default (spin up to 300,000 iterations before sleeping) two threads on
 * cores that other processes also use spin against them, and a training step becomes 5-10x
 * slower than with one thread (issue 11). */
#include <stdlib.h>
#include <unistd.h>

/* glibc passes argc, argv and envp to ELF constructors. */
__attribute__((constructor)) static void trajcat_omp_defaults(int argc, char** argv, char** envp) {
  (void)envp;
  if (getenv("OMP_WAIT_POLICY") != NULL || getenv("GOMP_SPINCOUNT") != NULL) return;
  if (setenv("OMP_WAIT_POLICY", "passive", 0) != 0) return;
  if (argc >= 1 && argv != NULL) execv("/proc/self/exe", argv);
}
