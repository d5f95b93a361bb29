#include "trajcat/sim/scene_mjcf.h"

#include <fmt/format.h>

#include "trajcat/sim/robot.h"

namespace trajcat::sim {

std::string scene_mjcf(const std::string& model_name, const SceneObjects& objects) {
  return fmt::format(R"(<mujoco model="{name}">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{dt}" integrator="Euler" cone="elliptic" impratio="5"/>
  <size njmax="1500" nconmax="400"/>
  <visual>
    <global offwidth="1280" offheight="960" azimuth="160" elevation="-25"/>
    <quality shadowsize="4096" offsamples="4"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.4 0.4 0.4" specular="0.1 0.1 0.1"/>
    <map znear="0.01"/>
  </visual>
  <default>
    <geom solref="0.01 1" solimp="0.95 0.99 0.001"/>
    <default class="object">
      <geom contype="1" conaffinity="3" condim="4" friction="1 0.01 0.001" density="800"/>
    </default>
    <default class="fixture">
      <geom type="box" contype="1" conaffinity="3" condim="3" friction="0.8 0.01 0.001"/>
    </default>
    <default class="marker">
      <geom contype="0" conaffinity="0" group="2" material="target"/>
    </default>{robot_defaults}
  </default>
  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.55 0.65 0.8" rgb2="0.1 0.12 0.18"
             width="256" height="256"/>
    <texture name="floor" type="2d" builtin="checker" rgb1="0.32 0.34 0.37" rgb2="0.26 0.28 0.3"
             width="512" height="512"/>
    <texture name="wood" type="2d" builtin="flat" rgb1="0.62 0.46 0.3" mark="random"
             markrgb="0.55 0.4 0.26" random="0.2" width="256" height="256"/>
    <material name="floor" texture="floor" texrepeat="6 6" reflectance="0.05"/>
    <material name="table" rgba="0.78 0.76 0.72 1" reflectance="0.02"/>
    <material name="wood" texture="wood" rgba="1 1 1 1"/>
    <material name="metal" rgba="0.55 0.57 0.6 1" specular="0.6" shininess="0.6"/>
    <material name="robot_white" rgba="0.92 0.92 0.93 1" specular="0.4" shininess="0.5"/>
    <material name="robot_grey" rgba="0.45 0.47 0.5 1" specular="0.3"/>
    <material name="robot_dark" rgba="0.15 0.15 0.17 1"/>
    <material name="red" rgba="0.85 0.18 0.15 1"/>
    <material name="green" rgba="0.2 0.7 0.25 1"/>
    <material name="blue" rgba="0.2 0.35 0.85 1"/>
    <material name="yellow" rgba="0.95 0.8 0.15 1"/>
    <material name="target" rgba="0.15 0.75 0.3 0.6"/>{assets}
  </asset>
  <worldbody>
    <light name="key" pos="0.4 -0.6 1.8" dir="-0.3 0.4 -1" diffuse="0.7 0.7 0.7"
           specular="0.2 0.2 0.2" castshadow="true"/>
    <light name="fill" pos="-0.8 0.8 1.6" dir="0.5 -0.5 -1" diffuse="0.3 0.3 0.3"
           castshadow="false"/>
    <geom name="floor" type="plane" size="3 3 0.1" pos="0 0 -0.75" material="floor"
          contype="1" conaffinity="3"/>
    <body name="table" pos="{table_x} 0 0">
      <geom name="table_top" type="box" size="{table_hx} {table_hy} 0.025" pos="0 0 -0.025"
            material="table" contype="0" conaffinity="0"/>
      <!-- Objects collide with a plane, not with the table box: MuJoCo 2.2's box-box test adds
           spurious contacts at the corners of a much larger box. -->
      <geom name="table_surface" type="plane" size="{table_hx} {table_hy} 0.01" group="3"
            rgba="0 0 0 0" contype="1" conaffinity="3" friction="0.8 0.01 0.001"/>
      <geom type="box" size="0.025 0.025 0.36" pos="{leg_x} {leg_y} -0.39" material="metal"
            contype="0" conaffinity="0"/>
      <geom type="box" size="0.025 0.025 0.36" pos="-{leg_x} {leg_y} -0.39" material="metal"
            contype="0" conaffinity="0"/>
      <geom type="box" size="0.025 0.025 0.36" pos="{leg_x} -{leg_y} -0.39" material="metal"
            contype="0" conaffinity="0"/>
      <geom type="box" size="0.025 0.025 0.36" pos="-{leg_x} -{leg_y} -0.39" material="metal"
            contype="0" conaffinity="0"/>
    </body>
    <camera name="agentview" pos="0.6 0 0.55" xyaxes="0 1 0 -0.57 0 0.821" fovy="50"/>
    <camera name="perspective" pos="0.45 0.6 0.5" xyaxes="-0.737 0.676 0 -0.31 -0.338 0.889"
            fovy="45"/>
    <camera name="sideview" pos="-0.1 -1 0.5" xyaxes="1 0 0 0 0.355 0.935" fovy="45"/>
    <camera name="shoulderview" pos="-0.55 -0.55 0.7" xyaxes="0.676 -0.737 0 0.481 0.441 0.758"
            fovy="45"/>
    <camera name="topview" pos="-0.05 0 1.15" xyaxes="0 1 0 -1 0 0" fovy="50"/>{robot}{world}
  </worldbody>
  <contact>
    <exclude body1="table" body2="link0"/>
    <exclude body1="table" body2="link1"/>{contact}
  </contact>
  <actuator>{actuators}
  </actuator>
</mujoco>
)",
                     fmt::arg("name", model_name), fmt::arg("dt", kPhysicsTimestep),
                     fmt::arg("robot_defaults", robot_defaults_mjcf()),
                     fmt::arg("assets", objects.assets), fmt::arg("table_x", -0.15),
                     fmt::arg("table_hx", kTableHalfX), fmt::arg("table_hy", kTableHalfY),
                     fmt::arg("leg_x", kTableHalfX - 0.05), fmt::arg("leg_y", kTableHalfY - 0.05),
                     fmt::arg("robot", robot_body_mjcf()), fmt::arg("world", objects.worldbody),
                     fmt::arg("contact", objects.contact),
                     fmt::arg("actuators", robot_actuators_mjcf()));
}

}  // namespace trajcat::sim
