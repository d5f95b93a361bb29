// run_jobs: every job once, on several threads, and a failure reported as a serial run would.

#include "trajcat/core/parallel_jobs.h"

#include <gtest/gtest.h>

#include <atomic>
#include <mutex>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace trajcat {
namespace {

TEST(ParallelJobsTest, EveryJobRunsOnce) {
  for (int threads : {1, 2, 5, 64}) {
    std::vector<std::atomic<int>> runs(100);
    run_jobs(runs.size(), threads, [&](size_t i) { ++runs[i]; });
    for (size_t i = 0; i < runs.size(); ++i)
      EXPECT_EQ(runs[i], 1) << threads << " threads, job " << i;
  }
  run_jobs(0, 4, [](size_t) { FAIL() << "no job to run"; });
}

TEST(ParallelJobsTest, UsesSeveralThreads) {
  std::mutex mutex;
  std::set<std::thread::id> ids;
  std::atomic<int> waiting{0};
  run_jobs(2, 2, [&](size_t) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      ids.insert(std::this_thread::get_id());
    }
    ++waiting;
    while (waiting < 2) std::this_thread::yield();  // both jobs must be running at once
  });
  EXPECT_EQ(ids.size(), 2u);
}

TEST(ParallelJobsTest, OneThreadRunsInOrderOnTheCaller) {
  std::vector<size_t> order;
  const auto caller = std::this_thread::get_id();
  run_jobs(5, 1, [&](size_t i) {
    EXPECT_EQ(std::this_thread::get_id(), caller);
    order.push_back(i);
  });
  EXPECT_EQ(order, (std::vector<size_t>{0, 1, 2, 3, 4}));
}

TEST(ParallelJobsTest, LowestFailedJobIsReportedAndLaterJobsDoNotStart) {
  for (int threads : {1, 3}) {
    std::atomic<int> started{0};
    std::string what;
    try {
      run_jobs(1000, threads, [&](size_t i) {
        ++started;
        if (i == 7 || i == 9) throw std::runtime_error("job " + std::to_string(i));
      });
    } catch (const std::runtime_error& e) {
      what = e.what();
    }
    // Job 9 may run beside 7 on another thread; whichever fails first, 7 is reported.
    EXPECT_EQ(what, "job 7") << threads << " threads";
    EXPECT_LT(started, 1000) << threads << " threads";
  }
}

TEST(ParallelJobsTest, ThreadCountIsBounded) {
  EXPECT_EQ(job_threads(3, 8), 3);
  EXPECT_EQ(job_threads(100, 2), 2);
  EXPECT_EQ(job_threads(0, 4), 1);
  EXPECT_GE(job_threads(100, 0), 1);
  EXPECT_LE(job_threads(100, 0, 4), 4);
}

TEST(ParallelJobsTest, OrderedPipelineConsumesInOrderWithinTheLookahead) {
  for (int threads : {0, 1, 3}) {
    std::atomic<int> produced{0};
    std::atomic<int> ahead_max{0};
    std::atomic<int> consumed{0};
    std::vector<size_t> order;
    run_ordered<size_t>(
        50, threads, 4,
        [&](size_t i) {
          const int ahead = ++produced - consumed;
          int seen = ahead_max;
          while (ahead > seen && !ahead_max.compare_exchange_weak(seen, ahead)) {
          }
          return i * 10;
        },
        [&](size_t i, size_t&& value) {
          EXPECT_EQ(value, i * 10);
          order.push_back(i);
          ++consumed;
        });
    ASSERT_EQ(order.size(), 50u) << threads << " threads";
    for (size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], i);
    if (threads > 0) EXPECT_LE(ahead_max, 4 + 1) << threads << " threads";
  }
}

TEST(ParallelJobsTest, OrderedPipelineStopsAtTheFirstError) {
  for (int threads : {0, 2}) {
    std::vector<size_t> consumed;
    std::string what;
    try {
      run_ordered<int>(
          100, threads, 3,
          [&](size_t i) -> int {
            if (i == 6 || i == 7) throw std::runtime_error("produce " + std::to_string(i));
            return 0;
          },
          [&](size_t i, int&&) { consumed.push_back(i); });
    } catch (const std::runtime_error& e) {
      what = e.what();
    }
    EXPECT_EQ(what, "produce 6") << threads << " threads";
    EXPECT_EQ(consumed.size(), 6u) << threads << " threads";  // 0–5, nothing after the error

    what.clear();
    try {
      run_ordered<int>(
          100, threads, 3, [](size_t) { return 0; },
          [](size_t i, int&&) {
            if (i == 2) throw std::runtime_error("consume 2");
          });
    } catch (const std::runtime_error& e) {
      what = e.what();
    }
    EXPECT_EQ(what, "consume 2") << threads << " threads";
  }
}

}  // namespace
}  // namespace trajcat
