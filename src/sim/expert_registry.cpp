#include <fmt/ranges.h>

#include "sim/experts.h"
#include "trajcat/core/error.h"

namespace trajcat::sim {

std::unique_ptr<Expert> make_expert(const std::string& task, double fs,
                                    const ControllerConfig& controller,
                                    const ExpertConfig& config) {
  if (task == "lift") return make_lift_expert(fs, controller, config);
  if (task == "stack") return make_stack_expert(2, fs, controller, config);
  if (task == "stack3") return make_stack_expert(3, fs, controller, config);
  if (task == "peg-insert") return make_peg_insert_expert(fs, controller, config);
  if (task == "push") return make_push_expert(fs, controller, config);
  if (task == "drawer") return make_drawer_expert(fs, controller, config);
  if (task == "place") return make_place_expert(fs, controller, config);
  fail("no expert for task '{}': expected one of {}", task, fmt::join(task_names(), ", "));
}

}  // namespace trajcat::sim
