// The scripted demonstrator that stands in for the paper's 3D-mouse
// teleoperation. At the start of an episode it plans the task as a list of
// waypoints for the tool-centre point (position, yaw of the hand, gripper
// opening, duration); at every 10 Hz control step it interpolates along them
// with a minimum-jerk profile and turns the pose into joint targets by
// inverse kinematics on MuJoCo's Jacobian.
//
//   Lift   above the cube, down, close, up 15 cm, hold
//   Stack  as Lift to 12 cm, across above the base cube, down until the cube
//          sits 5 mm above the base's top, open, up
//   Roll   gripper closed, down behind the cube (on the robot's side), push
//          its upper half away from the robot so it tips over its far edge,
//          back and up
//
// Human-like variation, drawn from the episode's seed: the pace (each segment
// 0.8-1.25x its nominal duration, plus up to 2 steps), the approach height
// (10-14 cm), the grasp point (+-3 mm), a sideways bow in the transfers (up to
// 1.5 cm) and short pauses before closing or opening the gripper.
#pragma once

#include <Eigen/Dense>
#include <cstdint>
#include <random>
#include <vector>

#include "ik.h"
#include "scene.h"
#include "tasks.h"

namespace slv::sim {

struct Waypoint {
  Eigen::Vector3d tcp;            // where the segment ends, world frame
  double yaw = 0;                 // hand yaw at the end (rad, as in gripper_down_rotation)
  double gripper = kGripperOpen;  // finger opening at the end (m)
  int steps = 1;                  // control steps the segment takes
  Eigen::Vector3d bow = Eigen::Vector3d::Zero();  // sideways offset at the segment's middle
};

class Demonstrator {
 public:
  // Plans the task from the scene's current state (the cubes' poses). The
  // scene must outlive the demonstrator.
  Demonstrator(const Scene& scene, const TaskGoal& goal, uint64_t seed);

  // Joint targets for the next control step; after the plan's end, the last ones.
  Joints next();
  bool finished() const { return segment_ >= plan_.size(); }
  // Control steps the whole plan takes.
  int planned_steps() const;
  const std::vector<Waypoint>& plan() const { return plan_; }

 private:
  InverseKinematics ik_;
  std::vector<Waypoint> plan_;
  Waypoint start_;  // where the current segment began
  size_t segment_ = 0;
  int step_in_segment_ = 0;
  ArmAngles last_arm_{};  // the IK seed: the previous solution
  Joints last_targets_{};
};

}  // namespace slv::sim
