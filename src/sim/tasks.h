#pragma once
// Factories of the built-in tasks (one file each: task_<name>.cpp).

#include <memory>

#include "trajcat/sim/task.h"

namespace trajcat::sim {

std::unique_ptr<Task> make_lift_task();
std::unique_ptr<Task> make_stack_task(int blocks);  // 2: "stack", 3: "stack3"
std::unique_ptr<Task> make_peg_insert_task();
std::unique_ptr<Task> make_push_task();
std::unique_ptr<Task> make_drawer_task();
std::unique_ptr<Task> make_place_task();

}  // namespace trajcat::sim
