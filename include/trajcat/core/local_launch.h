#pragma once
/// Starting the ranks of a data-parallel job on this machine (`--nproc N`, docs/distributed.md):
/// N copies of this executable (/proc/self/exe) with this process's arguments minus the launcher
/// flag, each with the torchrun environment (RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE,
/// MASTER_ADDR, MASTER_PORT) set, rendezvousing at a free port of 127.0.0.1. Linux only.

#include <string>
#include <vector>

namespace trajcat {

struct LocalLaunchOptions {
  int nproc = 2;                          ///< ranks to start (≥ 1)
  std::vector<std::string> args;          ///< argv[1..] of every rank
  std::string master_addr = "127.0.0.1";  ///< where rank 0 serves the rendezvous
  int master_port = 0;                    ///< 0 = a free port of master_addr
  std::vector<std::string> extra_env;     ///< "NAME=value" set in every rank (e.g. threads)
  double stop_grace_s = 10.0;             ///< SIGTERM → SIGKILL delay when stopping ranks
};

/// Starts the ranks and waits for all of them. Returns when every rank exited with status 0.
/// When one exits non-zero or is killed by a signal, stops the others (SIGTERM, then SIGKILL
/// after stop_grace_s) and throws trajcat::Error naming the first failed rank and its status.
/// Each rank dies with this process (PR_SET_PDEATHSIG). Throws when fork/exec fail.
void launch_local_ranks(const LocalLaunchOptions& options);

/// This process's arguments without argv[0] (from /proc/self/cmdline).
std::vector<std::string> own_arguments();

/// `args` with every `name VALUE` and `name=VALUE` removed.
std::vector<std::string> without_option(const std::vector<std::string>& args,
                                        const std::string& name);

/// A TCP port that was free on `host` a moment ago (bound to port 0 and released).
int free_tcp_port(const std::string& host = "127.0.0.1");

}  // namespace trajcat
