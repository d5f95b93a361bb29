#include "trajcat/sim/robot.h"

#include <cmath>

#include <fmt/format.h>

#include "trajcat/sim/mujoco_model.h"

namespace trajcat::sim {

// Link geometry follows the Franka Panda's kinematic offsets (0.333, 0.316, 0.0825, 0.384,
// 0.088, 0.107 m). Arm links collide with the world (contype 2) but not with each other
// (conaffinity 0); the hand and fingers collide with everything else.
std::string robot_defaults_mjcf() {
  return R"(
    <default class="arm">
      <joint type="hinge" limited="true" armature="0.1" damping="60"/>
      <geom type="capsule" contype="2" conaffinity="0" material="robot_white" group="1"/>
      <position ctrllimited="true" forcelimited="true"/>
    </default>
    <default class="hand">
      <geom type="box" contype="1" conaffinity="1" material="robot_grey" condim="4"
            friction="1.5 0.02 0.002" solref="0.01 1" solimp="0.95 0.99 0.001" group="1"/>
    </default>
    <default class="finger">
      <joint type="slide" limited="true" range="0 0.04" armature="0.02" damping="40"/>
      <geom type="box" contype="1" conaffinity="1" material="robot_dark" condim="4"
            friction="2 0.05 0.002" solref="0.01 1" solimp="0.95 0.99 0.001" group="1"/>
      <position ctrllimited="true" ctrlrange="0 0.04" forcelimited="true" forcerange="-25 25"
                kp="500"/>
    </default>
)";
}

std::string robot_body_mjcf() {
  return R"(
    <body name="link0" pos="-0.5 0 0" childclass="arm">
      <geom type="cylinder" size="0.075 0.06" pos="0 0 0.06" mass="4" material="robot_grey"
            contype="0"/>
      <body name="link1" pos="0 0 0.333">
        <joint name="joint1" axis="0 0 1" range="-2.8973 2.8973" damping="100" armature="0.2"/>
        <geom fromto="0 0 -0.21 0 0 -0.02" size="0.06" mass="3"/>
        <geom type="cylinder" size="0.062 0.05" pos="0 0 0" euler="1.5708 0 0" mass="0.5"
              material="robot_grey"/>
        <body name="link2" pos="0 0 0">
          <joint name="joint2" axis="0 1 0" range="-1.7628 1.7628" damping="100" armature="0.2"/>
          <geom fromto="0 0 0.05 0 0 0.24" size="0.058" mass="3"/>
          <body name="link3" pos="0 0 0.316">
            <joint name="joint3" axis="0 0 1" range="-2.8973 2.8973"/>
            <geom fromto="0 0 -0.07 0 0 0" size="0.055" mass="2"/>
            <geom type="cylinder" size="0.056 0.05" pos="0.0825 0 0" euler="1.5708 0 0" mass="0.5"
                  material="robot_grey"/>
            <body name="link4" pos="0.0825 0 0">
              <joint name="joint4" axis="0 -1 0" range="-3.0718 -0.0698"/>
              <geom fromto="-0.0825 0 0.1 -0.0825 0 0.3" size="0.052" mass="2"/>
              <geom fromto="0 0 0 -0.0825 0 0.1" size="0.05" mass="0.5"/>
              <body name="link5" pos="-0.0825 0 0.384">
                <joint name="joint5" axis="0 0 1" range="-2.8973 2.8973" damping="15"
                       armature="0.05"/>
                <geom fromto="0 0 -0.08 0 0 -0.02" size="0.05" mass="1.5"/>
                <body name="link6" pos="0 0 0">
                  <joint name="joint6" axis="0 -1 0" range="-0.0175 3.7525" damping="15"
                         armature="0.05"/>
                  <geom type="cylinder" size="0.05 0.05" pos="0 0 0" euler="1.5708 0 0"
                        mass="1.2" material="robot_grey"/>
                  <geom fromto="0.02 0 0 0.088 0 0" size="0.045" mass="0.4"/>
                  <body name="link7" pos="0.088 0 0">
                    <joint name="joint7" axis="0 0 -1" range="-2.8973 2.8973" damping="8"
                           armature="0.03"/>
                    <geom type="cylinder" size="0.045 0.04" pos="0 0 -0.04" mass="0.5"
                          material="robot_grey"/>
                    <body name="hand" pos="0 0 -0.107" childclass="hand">
                      <geom name="palm" size="0.025 0.065 0.022" pos="0 0 -0.03" mass="0.6"/>
                      <geom name="wrist" type="cylinder" size="0.035 0.012" pos="0 0 -0.004"
                            mass="0.1" material="robot_dark"/>
                      <site name="eef" pos="0 0 -0.094" size="0.004" rgba="1 0.3 0.1 0.6"
                            group="3"/>
                      <camera name="eye_in_hand" pos="0.06 0 -0.03"
                              xyaxes="0 -1 0 0.857 0 -0.514" fovy="75"/>
                      <body name="finger_left" pos="0 0 -0.058" childclass="finger">
                        <joint name="finger_left" axis="0 1 0"/>
                        <geom name="finger_left" size="0.011 0.007 0.026" pos="0 0.007 -0.026"
                              mass="0.05"/>
                      </body>
                      <body name="finger_right" pos="0 0 -0.058" childclass="finger">
                        <joint name="finger_right" axis="0 -1 0"/>
                        <geom name="finger_right" size="0.011 0.007 0.026" pos="0 -0.007 -0.026"
                              mass="0.05"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
)";
}

std::string robot_actuators_mjcf() {
  return R"(
    <position name="joint1" joint="joint1" class="arm" kp="2000" ctrlrange="-2.8973 2.8973"
              forcerange="-150 150"/>
    <position name="joint2" joint="joint2" class="arm" kp="2000" ctrlrange="-1.7628 1.7628"
              forcerange="-150 150"/>
    <position name="joint3" joint="joint3" class="arm" kp="1500" ctrlrange="-2.8973 2.8973"
              forcerange="-120 120"/>
    <position name="joint4" joint="joint4" class="arm" kp="1500" ctrlrange="-3.0718 -0.0698"
              forcerange="-120 120"/>
    <position name="joint5" joint="joint5" class="arm" kp="400" ctrlrange="-2.8973 2.8973"
              forcerange="-40 40"/>
    <position name="joint6" joint="joint6" class="arm" kp="400" ctrlrange="-0.0175 3.7525"
              forcerange="-40 40"/>
    <position name="joint7" joint="joint7" class="arm" kp="200" ctrlrange="-2.8973 2.8973"
              forcerange="-40 40"/>
    <position name="finger_left" joint="finger_left" class="finger"/>
    <position name="finger_right" joint="finger_right" class="finger"/>
)";
}

RobotIndex::RobotIndex(const mjModel* model) {
  for (int i = 0; i < kArmDof; ++i) {
    const std::string name = fmt::format("joint{}", i + 1);
    int joint = require_id(model, mjOBJ_JOINT, name);
    qpos[i] = model->jnt_qposadr[joint];
    dof[i] = model->jnt_dofadr[joint];
    lower[i] = model->jnt_range[2 * joint];
    upper[i] = model->jnt_range[2 * joint + 1];
    actuator[i] = require_id(model, mjOBJ_ACTUATOR, name);
  }
  const char* fingers[2] = {"finger_left", "finger_right"};
  for (int i = 0; i < 2; ++i) {
    int joint = require_id(model, mjOBJ_JOINT, fingers[i]);
    finger_qpos[i] = model->jnt_qposadr[joint];
    finger_dof[i] = model->jnt_dofadr[joint];
    finger_actuator[i] = require_id(model, mjOBJ_ACTUATOR, fingers[i]);
    finger_body[i] = require_id(model, mjOBJ_BODY, fingers[i]);
  }
  hand_body = require_id(model, mjOBJ_BODY, "hand");
  eef_site = require_id(model, mjOBJ_SITE, "eef");
}

double RobotIndex::gripper_opening(const mjData* data) const {
  return data->qpos[finger_qpos[0]] + data->qpos[finger_qpos[1]];
}

bool RobotIndex::is_gripper_geom(const mjModel* model, int geom) const {
  int body = model->geom_bodyid[geom];
  return body == hand_body || body == finger_body[0] || body == finger_body[1];
}

}  // namespace trajcat::sim
