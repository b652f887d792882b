// The three tasks and their success checks, read from the physics state and
// never from images. A check compares the state now with the state at the
// start of the episode; the runner calls it after every control step.
//
// Thresholds (cube edge 4 cm, table top at z = 0, SI units):
//   moved       a cube moved when its centre is 3 cm or more from where it
//               started or it has turned by 30 degrees or more; moving a cube
//               the task does not name fails the episode (for Stack the base
//               cube may be nudged by up to 3 cm while the other is set down)
//   resting     speed below 2 cm/s and spin below 0.3 rad/s, not grasped
//   Lift        the named cube grasped and its centre 5 cm or more above its
//               resting height (bottom face 5 cm clear of the table)
//   Stack       the named cube resting on the base cube: centre 4 cm +- 1 cm
//               above the base's centre and within 2 cm of it horizontally,
//               the base on the table, the gripper touching neither
//   Roll        the named cube resting on the table (centre within 5 mm of its
//               resting height) with another face up: the face that was up at
//               the start now points at least 45 degrees away from vertical
#pragma once

#include <Eigen/Dense>
#include <array>
#include <random>
#include <string>

#include "layout.h"
#include "text/paraphrase.h"

namespace slv::sim {

enum class Task { Lift, Roll, Stack };
const char* task_name(Task t);             // "lift", "roll", "stack"
Task parse_task(const std::string& name);  // throws std::invalid_argument

struct TaskGoal {
  Task task = Task::Lift;
  CubeColour cube = CubeColour::Red;  // the cube to lift, roll, or put on top
  CubeColour base = CubeColour::Red;  // Stack only: the cube to put it on
};

struct CubeState {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // centre, world frame
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();
  bool grasped = false;          // both fingers touch it
  bool touches_gripper = false;  // any part of the hand or fingers touches it
};

struct WorldState {
  std::array<CubeState, kCubes> cubes;  // indexed by CubeColour
  CubeState& operator[](CubeColour c) { return cubes[static_cast<int>(c)]; }
  const CubeState& operator[](CubeColour c) const { return cubes[static_cast<int>(c)]; }
};

struct Thresholds {
  double half_size = 0.02;
  double moved_distance = 0.03, moved_angle = 0.5235987755982988;  // 30 degrees
  double resting_speed = 0.02, resting_spin = 0.3;
  double lift_height = 0.05;
  double stack_vertical_tolerance = 0.01, stack_horizontal_tolerance = 0.02;
  double on_table_tolerance = 0.005;
  double roll_min_angle = 0.7853981633974483;  // 45 degrees
};

struct Verdict {
  bool success = false;
  std::string reason;  // why it succeeded or, if not, what is missing
};

// Colours drawn at random: the cube uniformly; for Stack the base uniformly among the others.
TaskGoal random_goal(Task task, std::mt19937_64& rng);

Verdict judge(const TaskGoal& goal, const WorldState& start, const WorldState& now,
              const Thresholds& limits = Thresholds{});

// The goal as the language side knows it (text/paraphrase.h), and the paper's instruction for it:
// "Lift the red cube", "Roll the blue cube", "Stack the red cube to the green".
InstructionMeaning instruction_meaning(const TaskGoal& goal);
std::string canonical_instruction(const TaskGoal& goal);

}  // namespace slv::sim
