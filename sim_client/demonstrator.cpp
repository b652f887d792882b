#include "demonstrator.h"

#include <algorithm>
#include <cmath>

namespace slv::sim {
namespace {

// Heights of the TCP above the table (m). The TCP sits between the finger
// pads, so grasping a cube puts it at the cube's centre height.
constexpr double kGraspHeight = kCubeHalfSize;
constexpr double kLiftHeight = 0.15;
constexpr double kCarryHeight = 0.12;
constexpr double kReleaseGap = 0.005;  // Stack: the held cube's bottom above the base's top
constexpr double kPushHeight = 0.038;  // Roll: push point, 3/4 up the cube (tips, not slides)
constexpr double kPushReach = 0.035;   // Roll: how far past the cube's near face the push goes
constexpr double kHomeYaw = M_PI / 2;  // the home posture's hand yaw

// Variation drawn per episode, so that no two demonstrations are alike.
class Style {
 public:
  explicit Style(uint64_t seed)
      : rng_(seed), pace_(std::uniform_real_distribution<>(0.8, 1.25)(rng_)) {}

  int steps(int nominal) {
    return std::max(1, static_cast<int>(std::lround(nominal * pace_)) + extra_(rng_));
  }
  double approach_height() { return std::uniform_real_distribution<>(0.10, 0.14)(rng_); }
  Eigen::Vector3d grasp_offset() {
    std::uniform_real_distribution<> d(-0.003, 0.003);
    return {d(rng_), d(rng_), 0.0};
  }
  Eigen::Vector3d bow() {
    std::uniform_real_distribution<> d(-0.015, 0.015);
    return {d(rng_), d(rng_), 0.0};
  }
  int pause() { return std::uniform_int_distribution<>(0, 3)(rng_); }

 private:
  std::mt19937_64 rng_;
  double pace_;
  std::uniform_int_distribution<> extra_{0, 2};
};

Eigen::Vector3d at_height(const Eigen::Vector3d& xy, double z) {
  return {xy.x(), xy.y(), z};
}

// The cube's yaw about the vertical (its rotation's x axis in the table plane).
double cube_yaw(const Scene& scene, CubeColour c) {
  const Eigen::Matrix3d r = scene.cube_rotation(c);
  return std::atan2(r(1, 0), r(0, 0));
}

// The smallest distance from the other cubes' centres to the line through
// `from` along `direction` (unit, in the table plane), counting only cubes
// within `reach` of `from` along the line, either way when `both_ways`.
double clearance(const Scene& scene, CubeColour self, const Eigen::Vector2d& from,
                 const Eigen::Vector2d& direction, double reach, bool both_ways) {
  double nearest = 1.0;
  for (CubeColour other : kAllColours) {
    if (other == self) continue;
    const Eigen::Vector2d d = scene.cube_position(other).head<2>() - from;
    const double along = d.dot(direction);
    if (along > reach || along < (both_ways ? -reach : 0.0)) continue;
    nearest = std::min(nearest, std::abs(d.x() * direction.y() - d.y() * direction.x()));
  }
  return nearest;
}

Eigen::Vector2d unit(double angle) {
  return {std::cos(angle), std::sin(angle)};
}

// The hand yaw to grasp `cube` with: of the two finger axes that grip it
// square, the one whose open fingers pass farther from the other cubes, the
// one nearer home when both are clear.
double grasp_yaw_for(const Scene& scene, CubeColour cube) {
  const double first = nearest_grasp_yaw(cube_yaw(scene, cube), kHomeYaw);
  const double second = first + (first > kHomeYaw ? -M_PI / 2 : M_PI / 2);
  const Eigen::Vector2d at = scene.cube_position(cube).head<2>();
  // Fingers close along the TCP's y axis, (sin yaw, -cos yaw).
  auto finger_clearance = [&](double yaw) {
    return clearance(scene, cube, at, {std::sin(yaw), -std::cos(yaw)}, 0.08, true);
  };
  constexpr double kClear = 0.05;  // a neighbour's half-diagonal and a finger's width, with room
  const double a = finger_clearance(first), b = finger_clearance(second);
  return a >= kClear || a >= b ? first : second;
}

// Appends the moves that bring the open gripper down onto `cube` and close it.
void grasp(const Scene& scene, CubeColour cube, Style& style, std::vector<Waypoint>& plan) {
  const Eigen::Vector3d at = scene.cube_position(cube) + style.grasp_offset();
  const double yaw = grasp_yaw_for(scene, cube);
  const double above = style.approach_height();
  plan.push_back({at_height(at, above), yaw, kGripperOpen, style.steps(16), style.bow()});
  plan.push_back({at_height(at, kGraspHeight), yaw, kGripperOpen, style.steps(9)});
  plan.push_back({at_height(at, kGraspHeight), yaw, kGripperOpen, 1 + style.pause()});
  plan.push_back({at_height(at, kGraspHeight), yaw, 0.0, style.steps(6)});
}

std::vector<Waypoint> plan_lift(const Scene& scene, const TaskGoal& goal, Style& style) {
  std::vector<Waypoint> plan;
  grasp(scene, goal.cube, style, plan);
  const Waypoint held = plan.back();  // a copy: the next push_back may move the plan
  plan.push_back({at_height(held.tcp, kLiftHeight), held.yaw, 0.0, style.steps(12)});
  plan.push_back({plan.back().tcp, held.yaw, 0.0, style.steps(8)});
  return plan;
}

std::vector<Waypoint> plan_stack(const Scene& scene, const TaskGoal& goal, Style& style) {
  std::vector<Waypoint> plan;
  grasp(scene, goal.cube, style, plan);
  const double grip_yaw = plan.back().yaw;
  plan.push_back({at_height(plan.back().tcp, kCarryHeight), grip_yaw, 0.0, style.steps(10)});
  const Eigen::Vector3d base = scene.cube_position(goal.base);
  // Turn the held cube to the base's yaw on the way, so that it lands square.
  const double yaw = grip_yaw + std::remainder(cube_yaw(scene, goal.base) - grip_yaw, M_PI / 2);
  plan.push_back({at_height(base, kCarryHeight), yaw, 0.0, style.steps(18), style.bow()});
  const double release = base.z() + 2 * kCubeHalfSize + kReleaseGap;
  plan.push_back({at_height(base, release + 0.03), yaw, 0.0, style.steps(8)});
  plan.push_back({at_height(base, release), yaw, 0.0, style.steps(6)});
  plan.push_back({at_height(base, release), yaw, 0.0, 1 + style.pause()});
  plan.push_back({at_height(base, release), yaw, kGripperOpen, style.steps(6)});
  plan.push_back({at_height(base, kLiftHeight), yaw, kGripperOpen, style.steps(10)});
  return plan;
}

// The direction to push `cube` in for Roll: square to one of its faces (a push
// on an edge turns or slides it instead of tipping it), preferring room ahead
// for it to land and behind for the hand, then away from the robot.
Eigen::Vector2d push_direction(const Scene& scene, CubeColour cube) {
  const Eigen::Vector2d at = scene.cube_position(cube).head<2>();
  const Eigen::Vector2d outward = at.normalized();
  Eigen::Vector2d best = outward;
  double best_score = -1e9;
  for (int k = 0; k < 4; ++k) {
    const Eigen::Vector2d d = unit(cube_yaw(scene, cube) + k * M_PI / 2);
    const double room = std::min(clearance(scene, cube, at, d, 0.10, false),
                                 clearance(scene, cube, at, -d, 0.08, false));
    // Room counts until it is enough; then pushing away from the robot wins.
    const double score = std::min(room, 0.06) * 10 + d.dot(outward);
    if (score > best_score) best_score = score, best = d;
  }
  return best;
}

std::vector<Waypoint> plan_roll(const Scene& scene, const TaskGoal& goal, Style& style) {
  const Eigen::Vector3d cube = scene.cube_position(goal.cube);
  const Eigen::Vector2d direction = push_direction(scene, goal.cube);
  const Eigen::Vector3d away(direction.x(), direction.y(), 0.0);
  // Fingers closed and side by side across the push, so that they meet the
  // cube's face with their full width; a closed hand is the same turned by
  // 180 degrees, so the yaw nearer home is taken.
  const double along = std::atan2(away.y(), away.x());
  const double yaw_near_home = kHomeYaw + std::remainder(along - kHomeYaw, M_PI);
  const Eigen::Vector3d behind = cube - away * (kCubeHalfSize + 0.025);
  const Eigen::Vector3d through = cube + away * (kPushReach - kCubeHalfSize);
  std::vector<Waypoint> plan;
  plan.push_back({at_height(behind, style.approach_height()), yaw_near_home, 0.0, style.steps(16),
                  style.bow()});
  plan.push_back({at_height(behind, kPushHeight), yaw_near_home, 0.0, style.steps(10)});
  plan.push_back({at_height(behind, kPushHeight), yaw_near_home, 0.0, 1 + style.pause()});
  plan.push_back({at_height(through, kPushHeight), yaw_near_home, 0.0, style.steps(24)});
  plan.push_back({at_height(behind, kPushHeight + 0.02), yaw_near_home, 0.0, style.steps(8)});
  plan.push_back({at_height(behind, kLiftHeight), yaw_near_home, 0.0, style.steps(10)});
  return plan;
}

// Minimum-jerk progress along a segment, 0 at its start and 1 at its end.
double min_jerk(double t) {
  return t * t * t * (10 - 15 * t + 6 * t * t);
}

}  // namespace

Demonstrator::Demonstrator(const Scene& scene, const TaskGoal& goal, uint64_t seed) : ik_(scene) {
  Style style(seed);
  switch (goal.task) {
    case Task::Lift:
      plan_ = plan_lift(scene, goal, style);
      break;
    case Task::Stack:
      plan_ = plan_stack(scene, goal, style);
      break;
    case Task::Roll:
      plan_ = plan_roll(scene, goal, style);
      break;
  }
  const Joints now = scene.joints();
  std::copy(now.begin(), now.begin() + kArmJoints, last_arm_.begin());
  last_targets_ = now;
  start_ = {scene.tcp_position(), gripper_yaw(scene.tcp_rotation()), now[kArmJoints], 1};
}

int Demonstrator::planned_steps() const {
  int total = 0;
  for (const Waypoint& w : plan_) total += w.steps;
  return total;
}

Joints Demonstrator::next() {
  if (finished()) return last_targets_;
  const Waypoint& end = plan_[segment_];
  const double t = static_cast<double>(++step_in_segment_) / end.steps;
  const double s = min_jerk(t);
  const Eigen::Vector3d tcp =
      start_.tcp + s * (end.tcp - start_.tcp) + std::sin(M_PI * s) * end.bow;
  const double yaw = start_.yaw + s * std::remainder(end.yaw - start_.yaw, 2 * M_PI);
  const double gripper = start_.gripper + s * (end.gripper - start_.gripper);
  last_arm_ = ik_.solve_down(tcp, yaw, last_arm_).angles;
  std::copy(last_arm_.begin(), last_arm_.end(), last_targets_.begin());
  last_targets_[kArmJoints] = gripper;
  if (step_in_segment_ >= end.steps) {
    start_ = end;
    ++segment_;
    step_in_segment_ = 0;
  }
  return last_targets_;
}

}  // namespace slv::sim
