// trajcat sim collect: scripted-expert demonstrations at any control rate, written as
// robomimic HDF5 through the data layer (obs streams, actions, rewards, dones, states).

#include <cmath>
#include <memory>

#include <fmt/format.h>

#include "flag_checks.h"
#include "list_flags.h"
#include "sim_commands.h"
#include "trajcat/core/error.h"
#include "trajcat/core/output_guard.h"
#include "trajcat/data/dataset_io.h"
#include "trajcat/sim/collect.h"

namespace trajcat::cli {
namespace {

struct CollectArgs {
  std::string task;
  double fs = 20.0;
  int episodes = 10;
  uint64_t seed = 0;
  std::string out;
  bool keep_failures = false;
  int max_attempts = 0;
  double time_limit = 0.0;
  std::string cameras;
  int image_size = 84;
  bool overwrite = false;
  SimFlags sim;
};

void run(const CollectArgs& a) {
  check_output({"--out", a.out, FileKind::kHdf5}, {}, a.overwrite);
  data::check_output_path(a.out);
  sim::CollectOptions o;
  o.task = a.task;
  o.fs = a.fs;
  o.episodes = a.episodes;
  o.seed = a.seed;
  o.keep_failures = a.keep_failures;
  o.max_attempts = a.max_attempts;
  o.time_limit_s = a.time_limit;
  o.cameras = parse_string_list(a.cameras);
  o.image_size = a.image_size;
  o.controller = a.sim.controller();
  o.expert = a.sim.expert();
  o.source = a.out;
  sim::CollectResult r = sim::collect_demonstrations(o);
  data::save_dataset(r.dataset, a.out);
  fmt::print(
      "wrote {} demonstrations of '{}' at {:g} Hz ({} frames, {:.1f} s mean, seeds {}..{}, "
      "{} failed{}) → {}\n",
      r.dataset.episodes.size(), a.task, a.fs, r.dataset.num_frames(), r.mean_duration_s, a.seed,
      r.last_seed, r.failed,
      o.cameras.empty()
          ? ""
          : fmt::format("; cameras {} at {}×{}", a.cameras, a.image_size, a.image_size),
      a.out);
}

}  // namespace

void add_sim_collect_command(CLI::App& sim) {
  auto a = std::make_shared<CollectArgs>();
  CLI::App* cmd =
      sim.add_subcommand("collect", "Record scripted-expert demonstrations as robomimic HDF5");
  cmd->add_option("--task", a->task, "task name (trajcat sim tasks)")->required();
  cmd->add_option("--fs", a->fs, "control rate in Hz")->capture_default_str()->check(rate_hz());
  cmd->add_option("--episodes", a->episodes, "number of demonstrations")
      ->capture_default_str()
      ->check(count(1, 1000000));
  cmd->add_option("--seed", a->seed, "first seed; attempt i uses seed + i")->capture_default_str();
  cmd->add_option("--out", a->out, "output .hdf5 (written atomically)")->required();
  cmd->add_flag("--keep-failures", a->keep_failures,
                "keep episodes the expert failed (default: skip them, try the next seed)");
  cmd->add_option("--max-attempts", a->max_attempts,
                  "give up after this many episodes (default 2 · episodes + 10)")
      ->check(count(1, 10000000));
  cmd->add_option("--time-limit", a->time_limit, "episode limit in s (default: the task's)")
      ->check(seconds(0.01, 3600));
  cmd->add_option("--cameras", a->cameras,
                  "record these cameras' frames as obs/<camera>_image, e.g. "
                  "agentview,eye_in_hand (trajcat sim tasks lists them)")
      ->check(name_list());
  cmd->add_option("--image-size", a->image_size, "camera frames are N × N RGB pixels")
      ->capture_default_str()
      ->check(count(8, 960));
  add_overwrite_flag(*cmd, a->overwrite);
  a->sim.add_to(*cmd);
  cmd->callback([a] { run(*a); });
}

}  // namespace trajcat::cli
