#include "trajcat/nn/distributed.h"

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <string_view>
#include <vector>

#include <ATen/ATen.h>

#include "trajcat/core/error.h"

#ifdef TRAJCAT_WITH_C10D
#include <torch/csrc/distributed/c10d/FileStore.hpp>
#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#ifdef TRAJCAT_WITH_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif
#endif

namespace trajcat::nn {
namespace {

/// Integer environment variable, nullopt when unset. Throws naming the variable when malformed.
std::optional<long> env_int(const char* name) {
  const char* value = std::getenv(name);
  if (value == nullptr || *value == '\0') return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const long v = std::strtol(value, &end, 10);
  TRAJCAT_CHECK(errno == 0 && end != value && *end == '\0' && v >= INT_MIN && v <= INT_MAX,
                "environment variable {}='{}': expected an integer", name, value);
  return v;
}

std::chrono::milliseconds to_ms(double seconds) {
  return std::chrono::milliseconds(static_cast<int64_t>(seconds * 1000.0 + 0.5));
}

double resolve_timeout(double timeout_s) {
  if (timeout_s > 0) return timeout_s;
  const char* value = std::getenv("TRAJCAT_DIST_TIMEOUT");
  if (value == nullptr || *value == '\0') return kDefaultDistTimeoutS;
  char* end = nullptr;
  const double v = std::strtod(value, &end);
  TRAJCAT_CHECK(end != value && *end == '\0' && v > 0,
                "environment variable TRAJCAT_DIST_TIMEOUT='{}': expected a positive number of "
                "seconds",
                value);
  return v;
}

constexpr int64_t kBucketBytes = 16 << 20;

/// Tensors that can share one flat bucket.
bool same_kind(const at::Tensor& a, const at::Tensor& b) {
  return a.scalar_type() == b.scalar_type() && a.device() == b.device();
}

}  // namespace

std::optional<LaunchEnv> LaunchEnv::from_env() {
  const std::optional<long> world = env_int("WORLD_SIZE");
  if (!world) return std::nullopt;
  LaunchEnv env;
  TRAJCAT_CHECK(*world >= 1, "environment variable WORLD_SIZE={}: must be at least 1", *world);
  env.world_size = static_cast<int>(*world);
  const std::optional<long> rank = env_int("RANK");
  TRAJCAT_CHECK(rank || env.world_size == 1,
                "WORLD_SIZE={} is set but RANK is not (the torchrun convention sets both)",
                env.world_size);
  env.rank = static_cast<int>(rank.value_or(0));
  TRAJCAT_CHECK(env.rank >= 0 && env.rank < env.world_size,
                "environment variable RANK={}: expected 0 ≤ RANK < WORLD_SIZE = {}", env.rank,
                env.world_size);
  env.local_rank = static_cast<int>(env_int("LOCAL_RANK").value_or(env.rank));
  env.local_world_size = static_cast<int>(env_int("LOCAL_WORLD_SIZE").value_or(env.world_size));
  TRAJCAT_CHECK(env.local_rank >= 0, "environment variable LOCAL_RANK={}: must be ≥ 0",
                env.local_rank);
  const char* addr = std::getenv("MASTER_ADDR");
  TRAJCAT_CHECK(env.world_size == 1 || (addr != nullptr && *addr != '\0'),
                "WORLD_SIZE={} is set but MASTER_ADDR is not (the address of rank 0's machine)",
                env.world_size);
  if (addr != nullptr && *addr != '\0') env.master_addr = addr;
  env.master_port = static_cast<int>(env_int("MASTER_PORT").value_or(29500));
  TRAJCAT_CHECK(env.master_port >= 1 && env.master_port <= 65535,
                "environment variable MASTER_PORT={}: expected a port in [1, 65535]",
                env.master_port);
  return env;
}

#ifdef TRAJCAT_WITH_C10D

struct Distributed::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroup> gloo;
#ifdef TRAJCAT_WITH_NCCL
  c10::intrusive_ptr<c10d::ProcessGroup> nccl;  ///< created on the first CUDA collective
#endif
  int64_t barriers = 0;
  std::string where;  ///< "127.0.0.1:29500" or "file /tmp/x", for messages

  c10d::ProcessGroup& group_for(const at::Tensor& t, int rank, int world) {
#ifdef TRAJCAT_WITH_NCCL
    if (t.is_cuda()) {
      if (!nccl) {
        auto options = c10d::ProcessGroupNCCL::Options::create();
        options->timeout = gloo_timeout;
        nccl = c10::make_intrusive<c10d::ProcessGroupNCCL>(
            c10::make_intrusive<c10d::PrefixStore>("nccl", store), rank, world, options);
      }
      return *nccl;
    }
#else
    TRAJCAT_CHECK(!t.is_cuda(),
                  "distributed: tensors are on {} but this build of trajcat has no NCCL (build "
                  "against a CUDA libtorch)",
                  t.device().str());
#endif
    (void)rank;
    (void)world;
    return *gloo;
  }
  std::chrono::milliseconds gloo_timeout{60000};
};

namespace {

/// Runs a collective and waits; any c10d/Gloo failure becomes a trajcat::Error.
template <typename F>
void run_collective(const char* what, int rank, int world, double timeout_s, F&& f) {
  try {
    c10::intrusive_ptr<c10d::Work> work = f();
    work->wait();
  } catch (const trajcat::Error&) {
    throw;
  } catch (const std::exception& e) {
    std::string detail = e.what();
    detail = detail.substr(0, detail.find('\n'));
    throw trajcat::Error(fmt::format(
        "distributed: rank {} of {}: {} failed — another rank died, stopped or did not answer "
        "within {:g} s ({})",
        rank, world, what, timeout_s, detail));
  }
}

std::shared_ptr<::gloo::transport::Device> gloo_device(const std::string& host) {
  if (const char* ifname = std::getenv("GLOO_SOCKET_IFNAME"); ifname && *ifname) {
    return c10d::ProcessGroupGloo::createDeviceForInterface(ifname);
  }
  if (host == "127.0.0.1" || host == "localhost" || host == "::1") {
    return c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1");
  }
  return c10d::ProcessGroupGloo::createDefaultDevice();
}

}  // namespace

bool Distributed::available() { return true; }

std::shared_ptr<Distributed> Distributed::connect_tcp(int rank, int world_size,
                                                      const std::string& host, int port,
                                                      double timeout_s) {
  TRAJCAT_CHECK(world_size >= 1 && rank >= 0 && rank < world_size,
                "distributed: rank {} of world size {} is impossible", rank, world_size);
  TRAJCAT_CHECK(port >= 1 && port <= 65535, "distributed: port {} outside [1, 65535]", port);
  auto impl = std::make_unique<Impl>();
  impl->where = fmt::format("{}:{}", host, port);
  impl->gloo_timeout = to_ms(timeout_s);
  try {
    c10d::TCPStoreOptions so;
    so.port = static_cast<uint16_t>(port);
    so.isServer = rank == 0;
    so.numWorkers = static_cast<size_t>(world_size);
    so.waitWorkers = true;
    so.timeout = impl->gloo_timeout;
    impl->store = c10::make_intrusive<c10d::TCPStore>(host, so);
    auto options = c10d::ProcessGroupGloo::Options::create(impl->gloo_timeout);
    options->devices.push_back(gloo_device(host));
    impl->gloo = c10::make_intrusive<c10d::ProcessGroupGloo>(
        c10::make_intrusive<c10d::PrefixStore>("gloo", impl->store), rank, world_size, options);
  } catch (const std::exception& e) {
    std::string detail = e.what();
    detail = detail.substr(0, detail.find('\n'));
    throw trajcat::Error(fmt::format(
        "distributed: rank {} of {}: rendezvous at {} failed within {:g} s — are all {} ranks "
        "started with the same MASTER_ADDR/MASTER_PORT, is the port free on rank 0's machine and "
        "open in its firewall? ({})",
        rank, world_size, impl->where, timeout_s, world_size, detail));
  }
  return std::shared_ptr<Distributed>(
      new Distributed(rank, world_size, timeout_s, std::move(impl)));
}

std::shared_ptr<Distributed> Distributed::connect_file(int rank, int world_size,
                                                       const std::string& path, double timeout_s) {
  TRAJCAT_CHECK(world_size >= 1 && rank >= 0 && rank < world_size,
                "distributed: rank {} of world size {} is impossible", rank, world_size);
  auto impl = std::make_unique<Impl>();
  impl->where = "file " + path;
  impl->gloo_timeout = to_ms(timeout_s);
  try {
    impl->store = c10::make_intrusive<c10d::FileStore>(path, world_size);
    impl->store->setTimeout(impl->gloo_timeout);
    auto options = c10d::ProcessGroupGloo::Options::create(impl->gloo_timeout);
    options->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    impl->gloo = c10::make_intrusive<c10d::ProcessGroupGloo>(
        c10::make_intrusive<c10d::PrefixStore>("gloo", impl->store), rank, world_size, options);
  } catch (const std::exception& e) {
    std::string detail = e.what();
    detail = detail.substr(0, detail.find('\n'));
    throw trajcat::Error(
        fmt::format("distributed: rank {} of {}: rendezvous through {} failed within {:g} s ({})",
                    rank, world_size, impl->where, timeout_s, detail));
  }
  return std::shared_ptr<Distributed>(
      new Distributed(rank, world_size, timeout_s, std::move(impl)));
}

void Distributed::broadcast(const std::vector<at::Tensor>& tensors) {
  if (!active() || tensors.empty()) return;
  at::NoGradGuard no_grad;
  size_t i = 0;
  while (i < tensors.size()) {
    // One bucket: consecutive tensors of one dtype and device up to kBucketBytes.
    std::vector<at::Tensor> members;
    int64_t bytes = 0;
    const at::Tensor& head = tensors[i];
    while (i < tensors.size() && same_kind(tensors[i], head) &&
           (members.empty() || bytes + tensors[i].nbytes() <= kBucketBytes)) {
      bytes += static_cast<int64_t>(tensors[i].nbytes());
      members.push_back(tensors[i++]);
    }
    std::vector<at::Tensor> flat{at::cat(
        [&] {
          std::vector<at::Tensor> views;
          for (const auto& t : members) views.push_back(t.reshape({-1}));
          return views;
        }(),
        0)};
    run_collective("broadcast of the parameters from rank 0", rank_, world_size_, timeout_s_, [&] {
      c10d::BroadcastOptions bo;
      bo.rootRank = 0;
      return impl_->group_for(flat[0], rank_, world_size_).broadcast(flat, bo);
    });
    int64_t offset = 0;
    for (auto& t : members) {
      const int64_t n = t.numel();
      t.copy_(flat[0].narrow(0, offset, n).view(t.sizes()));
      offset += n;
    }
  }
}

void Distributed::sum_gradients(const std::vector<at::Tensor>& parameters,
                                std::vector<double>* scalars) {
  if (!active()) return;
  at::NoGradGuard no_grad;
  const bool with_scalars = scalars != nullptr && !scalars->empty();
  size_t i = 0;
  bool scalars_done = !with_scalars;
  while (i < parameters.size() || !scalars_done) {
    const auto options =
        i < parameters.size()
            ? at::TensorOptions(parameters[i].scalar_type()).device(parameters[i].device())
            : at::TensorOptions(at::kFloat);
    const size_t head = i;
    std::vector<size_t> members;
    int64_t bytes = 0, numel = 0;
    while (i < parameters.size() && same_kind(parameters[i], parameters[head]) &&
           (members.empty() || bytes + parameters[i].nbytes() <= kBucketBytes)) {
      bytes += static_cast<int64_t>(parameters[i].nbytes());
      numel += parameters[i].numel();
      members.push_back(i++);
    }
    // The scalars ride in the last bucket, in its dtype (they are logged loss parts: float32
    // precision is plenty).
    const bool last = i >= parameters.size();
    const int64_t extra = last && !scalars_done ? static_cast<int64_t>(scalars->size()) : 0;
    // [gradients | one has-gradient count per member | scalars]
    const int64_t flags = static_cast<int64_t>(members.size());
    at::Tensor flat = at::zeros({numel + flags + extra}, options);
    int64_t offset = 0;
    std::vector<double> has_gradient(members.size(), 0.0);
    for (size_t k = 0; k < members.size(); ++k) {
      const at::Tensor& g = parameters[members[k]].grad();
      const int64_t n = parameters[members[k]].numel();
      if (g.defined()) {
        flat.narrow(0, offset, n).copy_(g.reshape({-1}));
        has_gradient[k] = 1.0;
      }
      offset += n;
    }
    flat.narrow(0, numel, flags).copy_(at::tensor(has_gradient, at::kDouble).to(options));
    if (extra > 0) {
      at::Tensor s = at::tensor(*scalars, at::kDouble).to(options);
      flat.narrow(0, numel + flags, extra).copy_(s);
    }
    std::vector<at::Tensor> buffers{flat};
    run_collective("all-reduce of the gradients", rank_, world_size_, timeout_s_,
                   [&] { return impl_->group_for(flat, rank_, world_size_).allreduce(buffers); });
    const at::Tensor counts = flat.narrow(0, numel, flags).to(at::kCPU, at::kDouble).contiguous();
    const double* count = counts.data_ptr<double>();
    offset = 0;
    for (size_t k = 0; k < members.size(); ++k) {
      const at::Tensor& p = parameters[members[k]];
      const int64_t n = p.numel();
      at::Tensor sum = flat.narrow(0, offset, n).view(p.sizes());
      // A parameter that got a gradient on some rank gets the sum on every rank, so that all
      // update the same parameters (trainers clear gradients to undefined between steps); one
      // that got none anywhere stays without.
      if (p.grad().defined())
        p.mutable_grad().copy_(sum);
      else if (count[k] > 0)
        p.mutable_grad() = sum.clone();
      offset += n;
    }
    if (extra > 0) {
      at::Tensor s = flat.narrow(0, numel + flags, extra).to(at::kCPU, at::kDouble).contiguous();
      for (int64_t k = 0; k < extra; ++k) (*scalars)[static_cast<size_t>(k)] = s[k].item<double>();
      scalars_done = true;
    }
  }
}

double Distributed::sum(double value) {
  if (!active()) return value;
  std::vector<at::Tensor> buffers{at::tensor({value}, at::kDouble)};
  run_collective("all-reduce of a scalar", rank_, world_size_, timeout_s_,
                 [&] { return impl_->gloo->allreduce(buffers); });
  return buffers[0].item<double>();
}

at::Tensor Distributed::all_gather_rows(const at::Tensor& local, int64_t global_rows) {
  if (!active()) return local;
  const auto [first, end] = shard(global_rows);
  TRAJCAT_CHECK(local.dim() >= 1 && local.size(0) == end - first,
                "distributed: rank {} gathers {} rows, its shard of {} has {}", rank_,
                local.dim() >= 1 ? local.size(0) : 0, global_rows, end - first);
  std::vector<int64_t> rows;
  int64_t max_rows = 0;
  for (int r = 0; r < world_size_; ++r) {
    rows.push_back((r + 1) * global_rows / world_size_ - r * global_rows / world_size_);
    max_rows = std::max(max_rows, rows.back());
  }
  at::Tensor detached = local.detach().contiguous();
  std::vector<int64_t> trailing(local.sizes().begin() + 1, local.sizes().end());
  int64_t row_numel = 1;
  for (int64_t d : trailing) row_numel *= d;
  at::Tensor padded = at::zeros({max_rows * row_numel}, detached.options());
  padded.narrow(0, 0, detached.numel()).copy_(detached.reshape({-1}));
  std::vector<std::vector<at::Tensor>> outputs(1);
  for (int r = 0; r < world_size_; ++r) outputs[0].push_back(at::empty_like(padded));
  std::vector<at::Tensor> inputs{padded};
  run_collective("all-gather of the batch rows", rank_, world_size_, timeout_s_, [&] {
    return impl_->group_for(padded, rank_, world_size_).allgather(outputs, inputs);
  });
  std::vector<at::Tensor> pieces;
  for (int r = 0; r < world_size_; ++r) {
    if (r == rank_) {
      pieces.push_back(local);
      continue;
    }
    std::vector<int64_t> shape{rows[static_cast<size_t>(r)]};
    shape.insert(shape.end(), trailing.begin(), trailing.end());
    pieces.push_back(outputs[0][static_cast<size_t>(r)]
                         .narrow(0, 0, rows[static_cast<size_t>(r)] * row_numel)
                         .view(shape));
  }
  return at::cat(pieces, 0);
}

void Distributed::wait_for_main(double timeout_s) {
  if (!active()) return;
  const double limit = timeout_s > 0 ? timeout_s : timeout_s_;
  const std::string key = fmt::format("trajcat/main_done/{}", impl_->barriers++);
  try {
    if (is_main()) {
      impl_->store->set(key, std::vector<uint8_t>{1});
    } else {
      impl_->store->wait({key}, to_ms(limit));
    }
  } catch (const std::exception& e) {
    std::string detail = e.what();
    detail = detail.substr(0, detail.find('\n'));
    throw trajcat::Error(fmt::format(
        "distributed: rank {} of {}: waiting for rank 0 (validation or checkpoint) failed — it "
        "died, stopped or did not finish within {:g} s ({})",
        rank_, world_size_, limit, detail));
  }
}

#else  // no c10d in this build

struct Distributed::Impl {};

bool Distributed::available() { return false; }

std::shared_ptr<Distributed> Distributed::connect_tcp(int, int world_size, const std::string&, int,
                                                      double) {
  throw trajcat::Error(fmt::format(
      "distributed training ({} ranks) needs libtorch's c10d with Gloo, and this build of "
      "trajcat has none (rebuild with libgloo-dev installed; see docs/distributed.md)",
      world_size));
}

std::shared_ptr<Distributed> Distributed::connect_file(int rank, int world_size,
                                                       const std::string& path, double t) {
  return connect_tcp(rank, world_size, path, 0, t);
}

void Distributed::broadcast(const std::vector<at::Tensor>&) {}
void Distributed::sum_gradients(const std::vector<at::Tensor>&, std::vector<double>*) {}
double Distributed::sum(double value) { return value; }
at::Tensor Distributed::all_gather_rows(const at::Tensor& local, int64_t) { return local; }
void Distributed::wait_for_main(double) {}

#endif

Distributed::Distributed(int rank, int world_size, double timeout_s, std::unique_ptr<Impl> impl)
    : rank_(rank), world_size_(world_size), timeout_s_(timeout_s), impl_(std::move(impl)) {}

Distributed::~Distributed() = default;

std::shared_ptr<Distributed> Distributed::single() {
  return std::shared_ptr<Distributed>(new Distributed(0, 1, kDefaultDistTimeoutS, nullptr));
}

std::shared_ptr<Distributed> Distributed::from_env(double timeout_s) {
  const std::optional<LaunchEnv> env = LaunchEnv::from_env();
  if (!env || env->world_size == 1) return single();
  return connect_tcp(env->rank, env->world_size, env->master_addr, env->master_port,
                     resolve_timeout(timeout_s));
}

std::pair<int64_t, int64_t> Distributed::shard(int64_t global_batch) const {
  TRAJCAT_CHECK(global_batch >= world_size_,
                "distributed: a global batch of {} rows cannot be split over {} ranks (every rank "
                "needs at least one row; raise --batch)",
                global_batch, world_size_);
  return {rank_ * global_batch / world_size_, (rank_ + 1) * global_batch / world_size_};
}

std::vector<int64_t> Distributed::keep_shard(const std::vector<int64_t>& rows) const {
  if (!active()) return rows;
  const auto [first, end] = shard(static_cast<int64_t>(rows.size()));
  return std::vector<int64_t>(rows.begin() + first, rows.begin() + end);
}

}  // namespace trajcat::nn
