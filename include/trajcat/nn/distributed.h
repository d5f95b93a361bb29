#pragma once
/// Data-parallel training on libtorch's c10d (DESIGN.md §9): a process group of `world_size`
/// ranks (ProcessGroupGloo on CPU; ProcessGroupNCCL for CUDA tensors where trajcat was built
/// against a CUDA libtorch), the torchrun launch conventions, and the few collectives the
/// trainers need. Nothing here is home-made networking: rendezvous is c10d's TCPStore (or
/// FileStore), collectives are c10d's.
///
/// Conventions the trainers follow (codec/cat_trainer.cpp, policy/policy_trainer.cpp):
/// - every rank draws the whole global batch of B windows from the same seeded stream and keeps
///   rows shard(B) = [r·B/W, (r+1)·B/W), so the sampler state is the same on every rank and does
///   not depend on W (a checkpoint resumes at any world size);
/// - each rank's loss is its share of the global loss (sums over its rows divided by the
///   global denominator), so sum_gradients() yields exactly the full-batch gradient;
/// - gradient clipping and the optimizer step run after the reduction, identically on every
///   rank; only rank 0 writes checkpoints and metrics.
///
/// World size 1 (Distributed::single(), or no WORLD_SIZE in the environment) makes every call a
/// no-op that touches no tensor. Every collective waits at most timeout(): a rank that died or
/// hangs makes the others throw trajcat::Error naming the operation and the rank, never hang.
/// Errors: trajcat::Error on a bad environment, a failed rendezvous, or a failed collective.

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <ATen/core/Tensor.h>

namespace trajcat::nn {

/// The torchrun environment: RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE, MASTER_ADDR,
/// MASTER_PORT.
struct LaunchEnv {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;
  int local_world_size = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;

  /// Reads the variables; nullopt when WORLD_SIZE is unset. Throws trajcat::Error naming the
  /// variable when one is malformed (not an integer, RANK outside [0, WORLD_SIZE), port outside
  /// [1, 65535]) or when WORLD_SIZE > 1 and RANK or MASTER_ADDR is missing.
  static std::optional<LaunchEnv> from_env();
};

/// Default collective timeout (seconds); TRAJCAT_DIST_TIMEOUT overrides it (see from_env).
inline constexpr double kDefaultDistTimeoutS = 60.0;

/// A process group (or the trivial group of one process).
class Distributed {
 public:
  /// The single-process group: rank 0 of 1; every collective is a no-op.
  static std::shared_ptr<Distributed> single();
  /// From the torchrun environment (LaunchEnv::from_env): single() when WORLD_SIZE is unset or
  /// 1, else a TCPStore rendezvous at MASTER_ADDR:MASTER_PORT (rank 0 serves it) and a Gloo
  /// group. `timeout_s` ≤ 0: TRAJCAT_DIST_TIMEOUT seconds if set, else kDefaultDistTimeoutS.
  /// GLOO_SOCKET_IFNAME picks the network interface Gloo binds (default: the address MASTER_ADDR
  /// is reached from, loopback for 127.0.0.1/localhost).
  static std::shared_ptr<Distributed> from_env(double timeout_s = 0.0);
  /// TCPStore rendezvous at host:port (rank 0 serves it, waiting up to timeout_s for the others).
  static std::shared_ptr<Distributed> connect_tcp(int rank, int world_size, const std::string& host,
                                                  int port,
                                                  double timeout_s = kDefaultDistTimeoutS);
  /// FileStore rendezvous through `path` (a file on a filesystem every rank sees; it must not
  /// exist from an earlier run); Gloo binds 127.0.0.1, so all ranks are on this machine. Used by
  /// the tests (ranks as threads of one process) and single-machine jobs.
  static std::shared_ptr<Distributed> connect_file(int rank, int world_size,
                                                   const std::string& path,
                                                   double timeout_s = kDefaultDistTimeoutS);
  /// True when this build has c10d (Gloo); the connect functions throw trajcat::Error otherwise.
  static bool available();

  ~Distributed();
  Distributed(const Distributed&) = delete;
  Distributed& operator=(const Distributed&) = delete;

  int rank() const { return rank_; }
  int world_size() const { return world_size_; }
  bool is_main() const { return rank_ == 0; }
  bool active() const { return world_size_ > 1; }
  double timeout_s() const { return timeout_s_; }

  /// Rows [first, second) of a global batch of `global_batch` rows that this rank keeps:
  /// [r·B/W, (r+1)·B/W). Throws trajcat::Error when B < W (a rank would get no row).
  std::pair<int64_t, int64_t> shard(int64_t global_batch) const;
  /// The rows of shard(rows.size()) of a globally drawn batch (all of them at world size 1).
  std::vector<int64_t> keep_shard(const std::vector<int64_t>& rows) const;

  /// Copies rank 0's values into `tensors` on every rank (parameters and buffers at the start),
  /// in flattened buckets. Every rank must pass tensors of the same shapes in the same order.
  void broadcast(const std::vector<at::Tensor>& tensors);

  /// Sums the gradients of `parameters` over the ranks in place (flattened into buckets of
  /// about 16 MB, one all-reduce each). Parameters without a gradient contribute zeros and stay
  /// without one. `scalars` (may be null) are summed in the same collective (e.g. loss parts for
  /// the log). Divides nothing: losses are already shares of the global loss (file comment).
  void sum_gradients(const std::vector<at::Tensor>& parameters,
                     std::vector<double>* scalars = nullptr);

  /// The sum of `value` over the ranks (a global denominator, a count).
  double sum(double value);

  /// Rows of every rank stacked in rank order: `local` [b_r, ...] on rank r, b_r the size of
  /// shard(global_rows) → [global_rows, ...]. The rows of this rank are `local` itself (gradients
  /// flow into them); the other ranks' rows are received copies without a graph. Shard sizes may
  /// differ by one (padded on the wire). Every rank must pass the same trailing shape and dtype;
  /// throws trajcat::Error when local has not b_r rows.
  at::Tensor all_gather_rows(const at::Tensor& local, int64_t global_rows);

  /// After work only rank 0 does (validation, a checkpoint), which may take longer than a
  /// collective may wait: rank 0 announces it is done (through the store) and goes on; the other
  /// ranks wait for that announcement up to `timeout_s` (≤ 0: timeout()). Every rank must call
  /// it at the same points. Where the store is TCP (served by rank 0), a rank 0 that died fails
  /// the wait at once; a non-zero rank that died fails rank 0 at the next collective.
  void wait_for_main(double timeout_s = kMainWorkTimeoutS);
  static constexpr double kMainWorkTimeoutS = 1800.0;

 private:
  struct Impl;
  Distributed(int rank, int world_size, double timeout_s, std::unique_ptr<Impl> impl);

  int rank_ = 0;
  int world_size_ = 1;
  double timeout_s_ = kDefaultDistTimeoutS;
  std::unique_ptr<Impl> impl_;
};

}  // namespace trajcat::nn
