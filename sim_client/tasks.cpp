#include "tasks.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace slv::sim {
namespace {

constexpr const char* kTaskNames[] = {"lift", "roll", "stack"};  // by Task

// The angle of the rotation that takes `from` to `to`.
double angle_between(const Eigen::Matrix3d& from, const Eigen::Matrix3d& to) {
  return Eigen::AngleAxisd(from.transpose() * to).angle();
}

bool moved(const CubeState& start, const CubeState& now, const Thresholds& t) {
  return (now.position - start.position).norm() >= t.moved_distance ||
         angle_between(start.rotation, now.rotation) >= t.moved_angle;
}

bool resting(const CubeState& c, const Thresholds& t) {
  return c.velocity.norm() < t.resting_speed && c.angular_velocity.norm() < t.resting_spin &&
         !c.grasped;
}

bool on_table(const CubeState& c, const Thresholds& t) {
  return std::abs(c.position.z() - t.half_size) <= t.on_table_tolerance;
}

std::string colour(CubeColour c) {
  return colour_name(c);
}

// Where a stacked cube came to rest against where it belongs, for the failure's reason ("2.5 cm
// beside the base's centre, 4.0 cm below its top"): a near miss reads apart from a cube set
// down anywhere.
std::string placement(double across_m, double up_m) {
  char text[96];
  std::snprintf(text, sizeof text, "%.1f cm beside the base's centre, %.1f cm %s its top",
                100 * across_m, 100 * std::abs(up_m), up_m < 0 ? "below" : "above");
  return text;
}

// The first cube other than those the task may move that has moved, as a
// failure; empty when none has.
std::string wrong_cube_moved(const TaskGoal& goal, const WorldState& start, const WorldState& now,
                             const Thresholds& t) {
  for (CubeColour c : kAllColours) {
    if (c == goal.cube) continue;
    if (goal.task == Task::Stack && c == goal.base) continue;  // judged on its own below
    if (moved(start[c], now[c], t)) return "the " + colour(c) + " cube was moved";
  }
  return "";
}

Verdict judge_lift(const TaskGoal& goal, const WorldState& now, const Thresholds& t) {
  const CubeState& cube = now[goal.cube];
  const double height = cube.position.z() - t.half_size;
  if (!cube.grasped) return {false, "the " + colour(goal.cube) + " cube is not held"};
  if (height < t.lift_height)
    return {false, "the " + colour(goal.cube) + " cube is not high enough"};
  return {true, "the " + colour(goal.cube) + " cube is held above the table"};
}

Verdict judge_stack(const TaskGoal& goal, const WorldState& start, const WorldState& now,
                    const Thresholds& t) {
  const CubeState& top = now[goal.cube];
  const CubeState& base = now[goal.base];
  const std::string names = "the " + colour(goal.cube) + " cube";
  if ((base.position - start[goal.base].position).norm() >= t.moved_distance || !on_table(base, t))
    return {false, "the " + colour(goal.base) + " base cube was moved"};
  if (top.grasped) return {false, names + " is still held"};
  const Eigen::Vector3d offset = top.position - base.position;
  const bool above = std::abs(offset.z() - 2 * t.half_size) <= t.stack_vertical_tolerance &&
                     offset.head<2>().norm() <= t.stack_horizontal_tolerance;
  if (!above) {
    return {false, names + " is not on the " + colour(goal.base) + " cube: " +
                       placement(offset.head<2>().norm(), offset.z() - 2 * t.half_size)};
  }
  if (top.touches_gripper || base.touches_gripper) return {false, "the gripper has not let go"};
  if (!resting(top, t)) return {false, names + " is not resting"};
  return {true, names + " rests on the " + colour(goal.base) + " cube"};
}

Verdict judge_roll(const TaskGoal& goal, const WorldState& start, const WorldState& now,
                   const Thresholds& t) {
  const CubeState& cube = now[goal.cube];
  const std::string names = "the " + colour(goal.cube) + " cube";
  if (cube.grasped) return {false, names + " is still held"};
  if (!on_table(cube, t)) return {false, names + " is not on the table"};
  // The cube's own axis that pointed up at the start, seen in the world now.
  const Eigen::Vector3d was_up = start[goal.cube].rotation.transpose() * Eigen::Vector3d::UnitZ();
  const double tilt = std::acos(std::clamp((cube.rotation * was_up).z(), -1.0, 1.0));
  if (tilt < t.roll_min_angle) {
    return {false, moved(start[goal.cube], cube, t) ? names + " was only pushed, not rolled"
                                                    : names + " was not rolled"};
  }
  if (cube.touches_gripper) return {false, "the gripper still touches " + names};
  if (!resting(cube, t)) return {false, names + " is not resting"};
  return {true, names + " rests on another face"};
}

}  // namespace

const char* task_name(Task t) {
  const int i = static_cast<int>(t);
  if (i < 0 || i >= static_cast<int>(std::size(kTaskNames)))
    throw std::invalid_argument("unknown task");
  return kTaskNames[i];
}

Task parse_task(const std::string& name) {
  for (size_t i = 0; i < std::size(kTaskNames); ++i)
    if (name == kTaskNames[i]) return static_cast<Task>(i);
  throw std::invalid_argument("unknown task \"" + name + "\" (lift, roll or stack)");
}

TaskGoal random_goal(Task task, std::mt19937_64& rng) {
  std::array<CubeColour, kCubes> order = kAllColours;
  std::shuffle(order.begin(), order.end(), rng);
  return {task, order[0], task == Task::Stack ? order[1] : order[0]};
}

Verdict judge(const TaskGoal& goal, const WorldState& start, const WorldState& now,
              const Thresholds& limits) {
  if (goal.task == Task::Stack && goal.cube == goal.base)
    throw std::invalid_argument("a cube cannot be stacked on itself");
  if (std::string wrong = wrong_cube_moved(goal, start, now, limits); !wrong.empty())
    return {false, wrong};
  switch (goal.task) {
    case Task::Lift:
      return judge_lift(goal, now, limits);
    case Task::Stack:
      return judge_stack(goal, start, now, limits);
    case Task::Roll:
      return judge_roll(goal, start, now, limits);
  }
  throw std::invalid_argument("unknown task");
}

InstructionMeaning instruction_meaning(const TaskGoal& goal) {
  const InstructionTask task = goal.task == Task::Lift   ? InstructionTask::Lift
                               : goal.task == Task::Roll ? InstructionTask::Roll
                                                         : InstructionTask::Stack;
  return {task, colour_name(goal.cube), goal.task == Task::Stack ? colour_name(goal.base) : ""};
}

std::string canonical_instruction(const TaskGoal& goal) {
  return slv::canonical_instruction(instruction_meaning(goal));
}

}  // namespace slv::sim
