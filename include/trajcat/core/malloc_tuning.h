#pragma once
/// Keeps freed memory in the process instead of giving it back to the kernel after every large
/// free, for programs that allocate and free many large buffers (decoded parquet pages, HDF5
/// reads, tensors of a training step).
///
/// With glibc's defaults every allocation over 128 KiB (adjusted upwards dynamically) is a fresh
/// mmap and every free of it an munmap, and the top of the heap is trimmed at 128 KiB, so the
/// same buffers are faulted in again and again. On the VMs this project runs on a page fault
/// costs ~10–20 µs: `trajcat inspect` of the G1 set took 10,500 minor faults and 0.22 s, with
/// this 2,700 faults and 0.10 s (docs/performance.md, "Start-up"). A training step frees its
/// activations at once (hundreds of MiB at the paper preset): with a 128 MiB trim threshold the
/// next step faulted them all in again, and the small CAT preset trained 2.6x slower without any
/// tuning (docs/performance.md, "Against the plain-PyTorch reference").
///
/// Called at the start of main by the trajcat programs, the benches and the test executables
/// (tests/support/test_main.cpp); a library never calls it on its own, so a program embedding
/// the libraries calls it itself.
/// Does nothing when the user tunes malloc (GLIBC_TUNABLES mentions malloc, or MALLOC_*_ is set).

namespace trajcat {

/// mallopt: M_MMAP_THRESHOLD 32 MiB, M_TRIM_THRESHOLD 2 GiB (the largest mallopt
/// takes): memory a step freed stays in the process for the next one. Returns whether it applied
/// them.
bool tune_malloc_for_large_buffers();

}  // namespace trajcat
