// The data-parallel layer (nn/distributed.h): the torchrun environment, shards, and the c10d
// collectives between ranks run as threads — broadcast, gradient sums, the all-gather that keeps
// gradients local, barriers, and a rank that stops answering.

#include "trajcat/nn/distributed.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <mutex>

#include <ATen/ATen.h>
#include <torch/autograd.h>

#include "support/distributed_ranks.h"
#include "support/test_support.h"
#include "trajcat/core/error.h"

namespace trajcat::nn {
namespace {

/// Sets environment variables for one test and restores them.
class ScopedEnv {
 public:
  using Vars = std::vector<std::pair<std::string, std::string>>;
  explicit ScopedEnv(const Vars& vars = {}) {
    for (const char* name :
         {"RANK", "WORLD_SIZE", "LOCAL_RANK", "LOCAL_WORLD_SIZE", "MASTER_ADDR", "MASTER_PORT"}) {
      const char* v = std::getenv(name);
      saved_.emplace_back(name, v ? std::optional<std::string>(v) : std::nullopt);
      unsetenv(name);
    }
    for (auto& [k, v] : vars) setenv(k.c_str(), v.c_str(), 1);
  }
  ~ScopedEnv() {
    for (auto& [k, v] : saved_) {
      if (v) {
        setenv(k.c_str(), v->c_str(), 1);
      } else {
        unsetenv(k.c_str());
      }
    }
  }

 private:
  std::vector<std::pair<std::string, std::optional<std::string>>> saved_;
};

TEST(DistributedTest, LaunchEnvReadsTorchrunVariables) {
  {
    ScopedEnv env;
    EXPECT_FALSE(LaunchEnv::from_env().has_value());
    EXPECT_FALSE(Distributed::from_env()->active());
  }
  {
    ScopedEnv env(ScopedEnv::Vars{{"RANK", "3"},
                                  {"WORLD_SIZE", "4"},
                                  {"LOCAL_RANK", "1"},
                                  {"MASTER_ADDR", "10.0.0.2"},
                                  {"MASTER_PORT", "29511"}});
    auto e = LaunchEnv::from_env();
    ASSERT_TRUE(e.has_value());
    EXPECT_EQ(e->rank, 3);
    EXPECT_EQ(e->world_size, 4);
    EXPECT_EQ(e->local_rank, 1);
    EXPECT_EQ(e->master_addr, "10.0.0.2");
    EXPECT_EQ(e->master_port, 29511);
  }
  {
    ScopedEnv env(ScopedEnv::Vars{{"RANK", "4"}, {"WORLD_SIZE", "4"}, {"MASTER_ADDR", "h"}});
    EXPECT_THROW(LaunchEnv::from_env(), Error);
  }
  {
    ScopedEnv env(ScopedEnv::Vars{{"RANK", "x"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}});
    EXPECT_THROW(LaunchEnv::from_env(), Error);
  }
  {
    ScopedEnv env(ScopedEnv::Vars{{"RANK", "0"}, {"WORLD_SIZE", "2"}});  // no MASTER_ADDR
    EXPECT_THROW(LaunchEnv::from_env(), Error);
  }
  {
    ScopedEnv env(ScopedEnv::Vars{{"WORLD_SIZE", "1"}});
    EXPECT_FALSE(Distributed::from_env()->active());
  }
}

TEST(DistributedTest, SingleProcessIsANoOp) {
  auto d = Distributed::single();
  EXPECT_EQ(d->rank(), 0);
  EXPECT_EQ(d->world_size(), 1);
  EXPECT_TRUE(d->is_main());
  EXPECT_EQ(d->shard(7), (std::pair<int64_t, int64_t>(0, 7)));
  EXPECT_EQ(d->keep_shard({4, 5, 6}), (std::vector<int64_t>{4, 5, 6}));
  at::Tensor p = at::ones({3}).requires_grad_(true);
  p.mutable_grad() = at::full({3}, 2.0);
  std::vector<double> s{1.5};
  d->sum_gradients({p}, &s);
  EXPECT_TRUE(p.grad().equal(at::full({3}, 2.0)));
  EXPECT_EQ(s[0], 1.5);
  EXPECT_EQ(d->sum(2.5), 2.5);
  at::Tensor x = at::arange(4.0);
  EXPECT_TRUE(d->all_gather_rows(x, 4).is_same(x));
}

TEST(DistributedTest, CollectivesAcrossTwoRanks) {
  TRAJCAT_REQUIRE_C10D();
  testing::ScratchDir dir;
  std::mutex mu;
  std::vector<at::Tensor> params_of(2), grads_of(2), local_grad_of(2);
  std::vector<double> sums(2), scalars(2);
  testing::run_ranks(2, dir.file("store"), 20.0, [&](int r, std::shared_ptr<Distributed> d) {
    EXPECT_EQ(d->rank(), r);
    EXPECT_EQ(d->world_size(), 2);
    // Uneven shards: 5 rows → [0, 2) and [2, 5).
    const std::pair<int64_t, int64_t> expected_shard =
        r == 0 ? std::pair<int64_t, int64_t>(0, 2) : std::pair<int64_t, int64_t>(2, 5);
    EXPECT_EQ(d->shard(5), expected_shard);
    const std::vector<int64_t> expected_rows =
        r == 0 ? std::vector<int64_t>{9, 8} : std::vector<int64_t>{7, 6, 5};
    EXPECT_EQ(d->keep_shard({9, 8, 7, 6, 5}), expected_rows);
    EXPECT_THROW(d->shard(1), Error);

    // Broadcast: rank 0's values everywhere (two dtypes: two buckets).
    at::Tensor w = at::full({2, 3}, static_cast<double>(r + 1), at::kFloat);
    at::Tensor i = at::full({4}, static_cast<int64_t>(10 * (r + 1)), at::kLong);
    d->broadcast({w, i});
    EXPECT_TRUE(w.equal(at::ones({2, 3})));
    EXPECT_TRUE(i.equal(at::full({4}, int64_t{10})));

    // Gradient sums; a parameter without a gradient anywhere stays without one, one with a
    // gradient on rank 1 only gets it on both; scalars ride along.
    at::Tensor a = at::zeros({3}).requires_grad_(true), b = at::zeros({2, 2}).requires_grad_(true),
               c = at::zeros({1}).requires_grad_(true), e = at::zeros({2}).requires_grad_(true);
    a.mutable_grad() = at::arange(3.0) * (r + 1);
    b.mutable_grad() = at::full({2, 2}, 0.25 * (r + 1));
    if (r == 1) e.mutable_grad() = at::full({2}, 4.0);
    std::vector<double> s{1.0 + r, 10.0};
    d->sum_gradients({a, b, c, e}, &s);
    EXPECT_TRUE(a.grad().allclose(at::arange(3.0) * 3));
    EXPECT_TRUE(b.grad().allclose(at::full({2, 2}, 0.75)));
    EXPECT_FALSE(c.grad().defined());
    ASSERT_TRUE(e.grad().defined());
    EXPECT_TRUE(e.grad().allclose(at::full({2}, 4.0)));
    EXPECT_DOUBLE_EQ(s[0], 3.0);
    EXPECT_DOUBLE_EQ(s[1], 20.0);
    EXPECT_DOUBLE_EQ(d->sum(0.5 + r), 2.0);

    // All-gather: rows in rank order, gradient only into this rank's rows.
    at::Tensor local =
        at::full({r == 0 ? 2 : 3, 2}, static_cast<double>(r + 1), at::kFloat).requires_grad_(true);
    at::Tensor all = d->all_gather_rows(local, 5);
    ASSERT_EQ(all.sizes(), (std::vector<int64_t>{5, 2}));
    EXPECT_TRUE(all.narrow(0, 0, 2).allclose(at::ones({2, 2})));
    EXPECT_TRUE(all.narrow(0, 2, 3).allclose(at::full({3, 2}, 2.0)));
    (all * at::arange(10.0).view({5, 2})).sum().backward();
    EXPECT_TRUE(local.grad().allclose(
        at::arange(10.0).view({5, 2}).narrow(0, r == 0 ? 0 : 2, r == 0 ? 2 : 3)));
    EXPECT_THROW(d->all_gather_rows(at::zeros({4, 2}), 5), Error);
    d->wait_for_main();
  });
}

TEST(DistributedTest, ARankThatStopsAnsweringFailsTheOthersWithinTheTimeout) {
  TRAJCAT_REQUIRE_C10D();
  testing::ScratchDir dir;
  double rank0_wait_s = 0;
  std::string message;
  testing::run_ranks(2, dir.file("store"), 1.5, [&](int r, std::shared_ptr<Distributed> d) {
    at::Tensor g = at::zeros({8}).requires_grad_(true);
    g.mutable_grad() = at::ones({8});
    d->sum_gradients({g});  // both alive
    if (r == 1) {
      // Alive but silent (a hung rank), then gone.
      std::this_thread::sleep_for(std::chrono::milliseconds(4000));
      return;
    }
    const auto t0 = std::chrono::steady_clock::now();
    try {
      d->sum_gradients({g});
      ADD_FAILURE() << "the all-reduce with a silent rank returned";
    } catch (const Error& e) {
      message = e.what();
    }
    rank0_wait_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  });
  EXPECT_NE(message.find("rank 0 of 2: all-reduce of the gradients failed"), std::string::npos)
      << message;
  EXPECT_LT(rank0_wait_s, 3.9);  // the timeout (1.5 s), not the silent rank's 4 s
}

TEST(DistributedTest, WaitingForRankZeroOutlastsACollectiveButNotForever) {
  TRAJCAT_REQUIRE_C10D();
  testing::ScratchDir dir;
  std::string message;
  testing::run_ranks(2, dir.file("store"), 0.5, [&](int r, std::shared_ptr<Distributed> d) {
    if (r == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1200));  // > timeout
    d->wait_for_main(10.0);  // rank 1 waits for rank 0's longer work
    if (r == 1) {
      try {
        d->wait_for_main(0.3);  // rank 0 never announces
        ADD_FAILURE() << "waiting for a silent rank 0 returned";
      } catch (const Error& e) {
        message = e.what();
      }
    }
  });
  EXPECT_NE(message.find("waiting for rank 0"), std::string::npos) << message;
}

}  // namespace
}  // namespace trajcat::nn
