#include "distributed_flags.h"

#include <cstdlib>
#include <string>
#include <thread>

#include "trajcat/core/error.h"
#include "trajcat/core/local_launch.h"
#include "trajcat/nn/distributed.h"

namespace trajcat::cli {

void DistributedFlags::add_to(CLI::App* cmd) {
  cmd->add_option("--nproc", nproc,
                  "data parallel: start N ranks on this machine (c10d Gloo; --batch is the "
                  "global batch); on several machines set RANK/WORLD_SIZE/MASTER_ADDR/"
                  "MASTER_PORT instead");
  cmd->add_option("--dist-timeout", timeout_s,
                  "seconds a collective waits for the other ranks before failing (default 60, "
                  "or TRAJCAT_DIST_TIMEOUT)");
}

bool DistributedFlags::launch(int threads) const {
  TRAJCAT_CHECK(nproc >= 0, "--nproc {}: must be ≥ 1", nproc);
  TRAJCAT_CHECK(timeout_s >= 0, "--dist-timeout {}: must be positive", timeout_s);
  if (nproc <= 1) return false;
  TRAJCAT_CHECK(std::getenv("WORLD_SIZE") == nullptr,
                "--nproc {} with WORLD_SIZE={} in the environment: use either --nproc (ranks on "
                "this machine) or the RANK/WORLD_SIZE variables of a launcher, not both",
                nproc, std::getenv("WORLD_SIZE"));
  TRAJCAT_CHECK(nn::Distributed::available(),
                "--nproc {}: this build of trajcat has no c10d/Gloo (install libgloo-dev and "
                "rebuild; see docs/distributed.md)",
                nproc);
  LocalLaunchOptions lo;
  lo.nproc = nproc;
  lo.args = without_option(own_arguments(), "--nproc");
  if (threads == 0) {
    // Split the cores instead of letting every rank take all of them.
    const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    lo.args.push_back("--threads");
    lo.args.push_back(std::to_string(std::max(1, cores / nproc)));
  }
  // Ranks share the cores: OpenMP threads that spin while waiting would starve the others.
  if (std::getenv("OMP_WAIT_POLICY") == nullptr) lo.extra_env.push_back("OMP_WAIT_POLICY=PASSIVE");
  launch_local_ranks(lo);
  return true;
}

std::shared_ptr<nn::Distributed> DistributedFlags::connect() const {
  return nn::Distributed::from_env(timeout_s);
}

}  // namespace trajcat::cli
