#pragma once
/// Runs independent jobs on a few threads, for work that is embarrassingly parallel and not
/// torch's (file decoding, evaluation cells): torch ops parallelize themselves.
///
///   run_jobs(files.size(), 4, [&](size_t i) { decoded[i] = decode(files[i]); });

#include <cstddef>
#include <functional>

namespace trajcat {

/// Calls job(i) once for every i in [0, count), on up to `threads` threads (the calling
/// thread is one of them; threads ≤ 1 runs everything in order on the caller). Jobs are
/// handed out in index order; after a job throws, no further job starts, and once the
/// running ones finish the exception of the lowest failed index is rethrown — the same error
/// a serial run would report first among those that ran.
void run_jobs(size_t count, int threads, const std::function<void(size_t)>& job);

/// The number of threads to use for `count` jobs when the caller asked for `requested`
/// (0 = one per core, at most `cap`): between 1 and count.
int job_threads(size_t count, int requested, int cap = 8);

}  // namespace trajcat
