#pragma once
// Factories of the task experts (one file each: expert_<task>.cpp).

#include <memory>

#include "trajcat/sim/expert.h"

namespace trajcat::sim {

std::unique_ptr<Expert> make_lift_expert(double fs, const ControllerConfig& c,
                                         const ExpertConfig& e);
std::unique_ptr<Expert> make_stack_expert(int blocks, double fs, const ControllerConfig& c,
                                          const ExpertConfig& e);
std::unique_ptr<Expert> make_peg_insert_expert(double fs, const ControllerConfig& c,
                                               const ExpertConfig& e);
std::unique_ptr<Expert> make_push_expert(double fs, const ControllerConfig& c,
                                         const ExpertConfig& e);
std::unique_ptr<Expert> make_drawer_expert(double fs, const ControllerConfig& c,
                                           const ExpertConfig& e);
std::unique_ptr<Expert> make_place_expert(double fs, const ControllerConfig& c,
                                          const ExpertConfig& e);

}  // namespace trajcat::sim
