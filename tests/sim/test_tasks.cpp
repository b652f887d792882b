// Success checks on fixed physics states: for each task a passing state and
// the failing ones the checks exist for (wrong cube, dropped, still held,
// only pushed, not resting), plus the instruction wording and the layouts.
#include <gtest/gtest.h>

#include <cmath>

#include "layout.h"
#include "tasks.h"

namespace slv::sim {
namespace {

constexpr double kHalf = 0.02;

// Three cubes resting on the table, square to the robot.
WorldState resting_cubes() {
  WorldState w;
  const double ys[kCubes] = {-0.15, 0.0, 0.15};
  for (int c = 0; c < kCubes; ++c) w.cubes[c].position = {0.5, ys[c], kHalf};
  return w;
}

Eigen::Matrix3d about_x(double angle) {
  return Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()).toRotationMatrix();
}

const TaskGoal kLiftRed{Task::Lift, CubeColour::Red, CubeColour::Red};
const TaskGoal kRollBlue{Task::Roll, CubeColour::Blue, CubeColour::Blue};
const TaskGoal kStackRedOnGreen{Task::Stack, CubeColour::Red, CubeColour::Green};

TEST(Lift, PassesWhenTheNamedCubeIsHeldHighEnough) {
  const WorldState start = resting_cubes();
  WorldState now = start;
  now[CubeColour::Red].position.z() = kHalf + 0.06;
  now[CubeColour::Red].grasped = now[CubeColour::Red].touches_gripper = true;
  EXPECT_TRUE(judge(kLiftRed, start, now).success) << judge(kLiftRed, start, now).reason;
}

TEST(Lift, FailsWhenLowWrongCubeOrDropped) {
  const WorldState start = resting_cubes();
  WorldState low = start;
  low[CubeColour::Red].position.z() = kHalf + 0.03;  // held, but only 3 cm up
  low[CubeColour::Red].grasped = true;
  EXPECT_EQ(judge(kLiftRed, start, low).reason, "the red cube is not high enough");

  WorldState wrong = start;  // the green cube lifted instead
  wrong[CubeColour::Green].position.z() = kHalf + 0.08;
  wrong[CubeColour::Green].grasped = true;
  EXPECT_EQ(judge(kLiftRed, start, wrong).reason, "the green cube was moved");

  WorldState dropped = start;  // lifted, then fallen back onto the table a little aside
  dropped[CubeColour::Red].position += Eigen::Vector3d(0.01, 0.02, 0);
  EXPECT_EQ(judge(kLiftRed, start, dropped).reason, "the red cube is not held");

  WorldState thrown = start;  // high up but not in the hand (falling)
  thrown[CubeColour::Red].position.z() = 0.2;
  EXPECT_FALSE(judge(kLiftRed, start, thrown).success);
}

TEST(Stack, PassesWhenTheCubeRestsOnTheBaseAndIsReleased) {
  const WorldState start = resting_cubes();
  WorldState now = start;
  now[CubeColour::Red].position =
      now[CubeColour::Green].position + Eigen::Vector3d(0.008, -0.005, 2 * kHalf + 0.002);
  EXPECT_TRUE(judge(kStackRedOnGreen, start, now).success)
      << judge(kStackRedOnGreen, start, now).reason;
}

TEST(Stack, FailsWhenHeldBesideTheBaseMovingOrOnTheWrongCube) {
  const WorldState start = resting_cubes();
  WorldState stacked = start;
  stacked[CubeColour::Red].position =
      stacked[CubeColour::Green].position + Eigen::Vector3d(0, 0, 2 * kHalf);

  WorldState held = stacked;
  held[CubeColour::Red].grasped = held[CubeColour::Red].touches_gripper = true;
  EXPECT_EQ(judge(kStackRedOnGreen, start, held).reason, "the red cube is still held");

  WorldState touching = stacked;  // fingers open but still against it
  touching[CubeColour::Red].touches_gripper = true;
  EXPECT_EQ(judge(kStackRedOnGreen, start, touching).reason, "the gripper has not let go");

  WorldState beside = start;  // set down next to the base
  beside[CubeColour::Red].position =
      start[CubeColour::Green].position + Eigen::Vector3d(0, 0.05, 0);
  EXPECT_EQ(judge(kStackRedOnGreen, start, beside).reason,
            "the red cube is not on the green cube: 5.0 cm beside the base's centre, 4.0 cm below "
            "its top");
  WorldState overhanging = stacked;  // on top, but too far out
  overhanging[CubeColour::Red].position += Eigen::Vector3d(0.02, 0.015, 0.002);
  EXPECT_EQ(judge(kStackRedOnGreen, start, overhanging).reason,
            "the red cube is not on the green cube: 2.5 cm beside the base's centre, 0.2 cm above "
            "its top");

  WorldState sliding = stacked;
  sliding[CubeColour::Red].velocity = {0.05, 0, 0};
  EXPECT_EQ(judge(kStackRedOnGreen, start, sliding).reason, "the red cube is not resting");

  WorldState on_blue = start;  // on the wrong cube: the blue one was not to be touched
  on_blue[CubeColour::Blue].position += Eigen::Vector3d(0.04, 0, 0);
  on_blue[CubeColour::Red].position =
      on_blue[CubeColour::Blue].position + Eigen::Vector3d(0, 0, 2 * kHalf);
  EXPECT_EQ(judge(kStackRedOnGreen, start, on_blue).reason, "the blue cube was moved");

  WorldState base_pushed = stacked;  // the base shoved 5 cm along the table
  base_pushed[CubeColour::Green].position += Eigen::Vector3d(0.05, 0, 0);
  base_pushed[CubeColour::Red].position += Eigen::Vector3d(0.05, 0, 0);
  EXPECT_EQ(judge(kStackRedOnGreen, start, base_pushed).reason, "the green base cube was moved");

  EXPECT_THROW(judge({Task::Stack, CubeColour::Red, CubeColour::Red}, start, start),
               std::invalid_argument);
}

TEST(Roll, PassesWhenTheCubeRestsOnAnotherFace) {
  const WorldState start = resting_cubes();
  WorldState now = start;
  now[CubeColour::Blue].rotation = about_x(M_PI / 2);  // a side face now up
  now[CubeColour::Blue].position += Eigen::Vector3d(0.0, 0.03, 0.0);
  EXPECT_TRUE(judge(kRollBlue, start, now).success) << judge(kRollBlue, start, now).reason;

  // A cube that started turned about the vertical still counts its own top face.
  WorldState turned = start;
  const Eigen::Matrix3d yaw = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  turned[CubeColour::Blue].rotation = yaw;
  WorldState rolled = turned;
  rolled[CubeColour::Blue].rotation = yaw * about_x(-M_PI / 2);
  EXPECT_TRUE(judge(kRollBlue, turned, rolled).success);
}

TEST(Roll, FailsWhenOnlyPushedHeldInTheAirOrWrongCube) {
  const WorldState start = resting_cubes();
  WorldState pushed = start;  // slid 6 cm and turned about the vertical: same face up
  pushed[CubeColour::Blue].position += Eigen::Vector3d(0.06, 0, 0);
  pushed[CubeColour::Blue].rotation =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_EQ(judge(kRollBlue, start, pushed).reason, "the blue cube was only pushed, not rolled");

  EXPECT_EQ(judge(kRollBlue, start, start).reason, "the blue cube was not rolled");

  WorldState held = start;
  held[CubeColour::Blue].rotation = about_x(M_PI / 2);
  held[CubeColour::Blue].grasped = true;
  EXPECT_EQ(judge(kRollBlue, start, held).reason, "the blue cube is still held");

  WorldState in_air = start;  // turned but not on the table (on top of another cube)
  in_air[CubeColour::Blue].rotation = about_x(M_PI / 2);
  in_air[CubeColour::Blue].position.z() = 3 * kHalf;
  EXPECT_EQ(judge(kRollBlue, start, in_air).reason, "the blue cube is not on the table");

  WorldState tipping = start;  // still turning over
  tipping[CubeColour::Blue].rotation = about_x(M_PI / 2);
  tipping[CubeColour::Blue].angular_velocity = {2.0, 0, 0};
  EXPECT_EQ(judge(kRollBlue, start, tipping).reason, "the blue cube is not resting");

  WorldState wrong = start;  // the red one rolled instead
  wrong[CubeColour::Red].rotation = about_x(M_PI / 2);
  EXPECT_EQ(judge(kRollBlue, start, wrong).reason, "the red cube was moved");
}

TEST(Instructions, UseThePapersWording) {
  EXPECT_EQ(canonical_instruction(kLiftRed), "Lift the red cube");
  EXPECT_EQ(canonical_instruction(kRollBlue), "Roll the blue cube");
  EXPECT_EQ(canonical_instruction(kStackRedOnGreen), "Stack the red cube to the green");
  EXPECT_EQ(parse_task("stack"), Task::Stack);
  EXPECT_THROW(parse_task("push"), std::invalid_argument);
  EXPECT_EQ(parse_colour("blue"), CubeColour::Blue);
  EXPECT_THROW(parse_colour("purple"), std::invalid_argument);
}

TEST(Layouts, TrainingArrangementsAndTestRange) {
  const std::vector<Arrangement> all = all_arrangements();
  EXPECT_EQ(all.size(), 120u);  // 6 x 5 x 4
  const Layout at = layout_at_slots(all[7]);
  for (int c = 0; c < kCubes; ++c) {
    EXPECT_EQ(at[c].x, kTrainingSlots[all[7][c]].x);
    EXPECT_EQ(at[c].yaw, 0.0);
  }
  std::mt19937_64 rng(5);
  for (int i = 0; i < 200; ++i) {
    const Layout l = random_test_layout(rng);
    for (int a = 0; a < kCubes; ++a) {
      EXPECT_GE(l[a].x, kTestRange.x_min);
      EXPECT_LE(l[a].x, kTestRange.x_max);
      EXPECT_LE(std::abs(l[a].y), kTestRange.y_max);
      EXPECT_LE(std::abs(l[a].yaw), kTestRange.yaw_max);
      for (int b = a + 1; b < kCubes; ++b)
        EXPECT_GE(std::hypot(l[a].x - l[b].x, l[a].y - l[b].y), kTestRange.min_distance);
    }
  }
}

}  // namespace
}  // namespace slv::sim
