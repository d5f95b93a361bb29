// trajcat sim expert-eval: the expert success table (tasks × rates × seeds) as markdown, with
// an optional JSON record.

#include <algorithm>
#include <thread>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "flag_checks.h"
#include "list_flags.h"
#include "sim_commands.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"
#include "trajcat/core/output_guard.h"
#include "trajcat/sim/expert_eval.h"

namespace trajcat::cli {
namespace {

struct EvalArgs {
  std::string tasks = "all";
  std::string rates = "10,16.7,25,50";
  int seeds = 100;
  uint64_t first_seed = 0;
  int jobs = 0;
  std::string json;
  bool overwrite = false;
  SimFlags sim;
};

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= text.size()) {
    size_t comma = text.find(',', start);
    if (comma == std::string::npos) comma = text.size();
    if (comma > start) out.push_back(text.substr(start, comma - start));
    start = comma + 1;
  }
  return out;
}

void run(const EvalArgs& a) {
  check_output({"--json", a.json, FileKind::kJson}, {}, a.overwrite);
  sim::ExpertEvalOptions options;
  options.tasks = a.tasks == "all" ? sim::task_names() : split(a.tasks);
  options.rates = parse_number_list(a.rates, "--fs");
  options.seeds = a.seeds;
  options.first_seed = a.first_seed;
  options.threads =
      a.jobs > 0 ? a.jobs : std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  options.controller = a.sim.controller();
  options.expert = a.sim.expert();
  auto progress = [](const sim::ExpertEvalCell& c, int done, int total) {
    fmt::print(stderr, "[expert-eval] {}/{} {} @ {:g} Hz: {}/{} succeeded ({:.1f} s)\n", done,
               total, c.task, c.fs, c.successes, c.seeds, c.wall_s);
  };
  std::vector<sim::ExpertEvalCell> cells = sim::evaluate_experts(options, progress);
  fmt::print("{}", sim::expert_table_markdown(cells));
  if (!a.json.empty()) {
    nlohmann::json record = {{"seeds", a.seeds},
                             {"first_seed", a.first_seed},
                             {"variability", !a.sim.no_variability},
                             {"speed_scale", a.sim.speed_scale},
                             {"controller", options.controller},
                             {"cells", sim::to_json(cells)}};
    write_file_atomic(a.json, record.dump(2) + "\n");
  }
}

}  // namespace

void add_sim_expert_eval_command(CLI::App& sim) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* cmd = sim.add_subcommand(
      "expert-eval", "Expert success table: every task at every rate over many seeds");
  cmd->add_option("--tasks", a->tasks, "comma-separated task names, or all")->capture_default_str();
  cmd->add_option("--fs", a->rates, "comma-separated control rates (Hz)")
      ->capture_default_str()
      ->check(rate_list());
  cmd->add_option("--seeds", a->seeds, "seeds per cell")
      ->capture_default_str()
      ->check(count(1, 1000000));
  cmd->add_option("--first-seed", a->first_seed, "first seed")->capture_default_str();
  cmd->add_option("--jobs", a->jobs, "worker threads (0 or default: all cores)")->check(threads());
  cmd->add_option("--json", a->json, "also write the cells as JSON to this file");
  add_overwrite_flag(*cmd, a->overwrite);
  a->sim.add_to(*cmd);
  cmd->callback([a] { run(*a); });
}

}  // namespace trajcat::cli
