#pragma once
/// The data-parallel flags of train-tokenizer and train-policy (docs/distributed.md):
/// `--nproc N` starts N local ranks of the same command (core/local_launch.h) and waits for
/// them; without it, the torchrun environment (RANK, WORLD_SIZE, ...) a scheduler set decides
/// (nn/distributed.h), and WORLD_SIZE unset means one process. `--dist-timeout S` bounds every
/// collective.

#include <memory>

#include <CLI/CLI.hpp>

namespace trajcat::nn {
class Distributed;
}

namespace trajcat::cli {

struct DistributedFlags {
  int nproc = 0;         ///< 0/1 = no local launch
  double timeout_s = 0;  ///< 0 = TRAJCAT_DIST_TIMEOUT or 60 s

  void add_to(CLI::App* cmd);
  /// With --nproc N > 1: starts the ranks, waits, returns true (the command is done; throws
  /// trajcat::Error when a rank failed). Otherwise false. `threads`: the command's --threads
  /// (0 = split this machine's cores over the ranks).
  bool launch(int threads) const;
  /// The process group from the environment (single process when WORLD_SIZE is unset).
  std::shared_ptr<nn::Distributed> connect() const;
};

}  // namespace trajcat::cli
