#pragma once
/// The shared scene every task builds on: floor, a table whose top is the plane z = 0, lights,
/// cameras and the robot (robot.h). A task adds its objects through SceneObjects.

#include <string>

namespace trajcat::sim {

/// MJCF a task contributes; each part is pasted inside the named element.
struct SceneObjects {
  std::string assets;     ///< inside <asset>: materials, textures
  std::string worldbody;  ///< inside <worldbody>: objects, fixtures, target markers
  std::string contact;    ///< inside <contact>: excludes / pairs (may be empty)
};

/// Materials every task may use: "red", "green", "blue", "yellow", "wood", "metal",
/// "target" (translucent, for goal markers), besides the robot's own.
/// Cameras: "agentview" (front, facing the robot), "perspective" (front-left, three-quarter),
/// "sideview", "shoulderview" (from behind the robot), "topview".
std::string scene_mjcf(const std::string& model_name, const SceneObjects& objects);

}  // namespace trajcat::sim
