#include <fmt/format.h>
#include <fmt/ranges.h>

#include "sim/tasks.h"
#include "trajcat/core/error.h"

namespace trajcat::sim {

std::vector<std::string> task_names() {
  return {"lift", "stack", "stack3", "peg-insert", "push", "drawer", "place"};
}

std::unique_ptr<Task> make_task(const std::string& name) {
  if (name == "lift") return make_lift_task();
  if (name == "stack") return make_stack_task(2);
  if (name == "stack3") return make_stack_task(3);
  if (name == "peg-insert") return make_peg_insert_task();
  if (name == "push") return make_push_task();
  if (name == "drawer") return make_drawer_task();
  if (name == "place") return make_place_task();
  fail("unknown task '{}': expected one of {}", name, fmt::join(task_names(), ", "));
}

}  // namespace trajcat::sim
