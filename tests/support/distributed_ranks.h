#pragma once
/// Runs the ranks of a data-parallel job as threads of the test process, connected through a
/// c10d FileStore (nn/distributed.h), and rethrows the first rank's exception.

#include <exception>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "trajcat/nn/distributed.h"

namespace trajcat::testing {

/// Calls body(rank, dist) on `world` threads; `store` is a path that does not exist yet.
template <typename Body>
void run_ranks(int world, const std::string& store, double timeout_s, Body body) {
  std::vector<std::exception_ptr> errors(static_cast<size_t>(world));
  std::vector<std::thread> threads;
  for (int r = 0; r < world; ++r) {
    threads.emplace_back([&, r] {
      try {
        std::shared_ptr<nn::Distributed> dist =
            nn::Distributed::connect_file(r, world, store, timeout_s);
        body(r, dist);
      } catch (...) {
        errors[static_cast<size_t>(r)] = std::current_exception();
      }
    });
  }
  for (auto& t : threads) t.join();
  for (auto& e : errors) {
    if (e) std::rethrow_exception(e);
  }
}

}  // namespace trajcat::testing

/// Skips the test when this build has no c10d.
#define TRAJCAT_REQUIRE_C10D()                                                      \
  do {                                                                              \
    if (!::trajcat::nn::Distributed::available()) {                                 \
      GTEST_SKIP() << "this build has no c10d/Gloo (libgloo-dev missing); skipped"; \
    }                                                                               \
  } while (false)
