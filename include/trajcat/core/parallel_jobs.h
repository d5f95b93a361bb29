#pragma once
/// Runs independent jobs on a few threads, for work that is embarrassingly parallel and not
/// torch's (file decoding, evaluation cells): torch ops parallelize themselves.
///
///   run_jobs(files.size(), 4, [&](size_t i) { decoded[i] = decode(files[i]); });

#include <condition_variable>
#include <cstddef>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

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

/// An ordered pipeline: `threads` worker threads call produce(i) → T for i in [0, count), at most
/// `lookahead` items ahead of the consumer, while the calling thread calls consume(i, T&&) for
/// every i in order as soon as item i is ready (so consuming overlaps producing). threads ≤ 0
/// produces and consumes in order on the caller. The first error in index order (of produce or
/// consume) stops the pipeline and is rethrown once the workers have finished their items.
template <class T, class Produce, class Consume>
void run_ordered(size_t count, int threads, size_t lookahead, Produce produce, Consume consume) {
  if (threads <= 0 || count <= 1) {
    for (size_t i = 0; i < count; ++i) consume(i, produce(i));
    return;
  }
  std::vector<std::optional<T>> items(count);
  std::vector<std::exception_ptr> errors(count);
  std::vector<bool> ready(count, false);
  std::mutex mutex;
  std::condition_variable changed;
  size_t next = 0, consumed = 0;
  bool stop = false;
  auto worker = [&] {
    for (;;) {
      size_t i;
      {
        std::unique_lock<std::mutex> lock(mutex);
        changed.wait(lock, [&] { return stop || next >= count || next < consumed + lookahead; });
        if (stop || next >= count) return;
        i = next++;
      }
      std::optional<T> item;
      std::exception_ptr error;
      try {
        item.emplace(produce(i));
      } catch (...) {
        error = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(mutex);
      items[i] = std::move(item);
      errors[i] = error;
      ready[i] = true;
      changed.notify_all();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
  std::exception_ptr failure;
  for (size_t i = 0; i < count && !failure; ++i) {
    std::optional<T> item;
    {
      std::unique_lock<std::mutex> lock(mutex);
      changed.wait(lock, [&] { return ready[i]; });
      failure = errors[i];
      item = std::move(items[i]);
    }
    if (!failure) {
      try {
        consume(i, std::move(*item));
      } catch (...) {
        failure = std::current_exception();
      }
    }
    std::lock_guard<std::mutex> lock(mutex);
    consumed = i + 1;
    stop = failure != nullptr;
    changed.notify_all();
  }
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

}  // namespace trajcat
