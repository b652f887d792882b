// The Panda scene against an independent forward kinematics from Franka's DH table, joint limits,
// the inverse kinematics, a grasp that must hold a cube through fast shaking, and load errors.
// The grasp and timing tests print their measurements (slip, squeeze, penetration, step cost).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "ik.h"
#include "scene.h"

namespace slv::sim {
namespace {

using Pose = Eigen::Isometry3d;

// Franka's modified (Craig) DH convention: Rot_x(alpha) Trans_x(a) Rot_z(theta) Trans_z(d).
Pose dh_link(double a, double d, double alpha, double theta) {
  Pose t = Pose::Identity();
  t.rotate(Eigen::AngleAxisd(alpha, Eigen::Vector3d::UnitX()));
  t.translate(Eigen::Vector3d(a, 0, 0));
  t.rotate(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()));
  t.translate(Eigen::Vector3d(0, 0, d));
  return t;
}

// The TCP from the DH table: flange 0.107 m along joint 7, hand turned -45 degrees about z, TCP
// 0.1034 m further along the hand's z. The base is the world origin.
Pose franka_tcp(const ArmAngles& q) {
  struct Row {
    double a, d, alpha;
  };
  const Row rows[kArmJoints] = {
      {0, 0.333, 0},         {0, 0, -M_PI / 2},           {0, 0.316, M_PI / 2},
      {0.0825, 0, M_PI / 2}, {-0.0825, 0.384, -M_PI / 2}, {0, 0, M_PI / 2},
      {0.088, 0, M_PI / 2}};
  Pose t = Pose::Identity();
  for (int i = 0; i < kArmJoints; ++i) t = t * dh_link(rows[i].a, rows[i].d, rows[i].alpha, q[i]);
  t = t * dh_link(0, 0.107, 0, 0);  // flange
  t.rotate(Eigen::AngleAxisd(-M_PI / 4, Eigen::Vector3d::UnitZ()));
  t.translate(Eigen::Vector3d(0, 0, 0.1034));
  return t;
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

ArmAngles random_arm(std::mt19937_64& rng) {
  ArmAngles q;
  for (int j = 0; j < kArmJoints; ++j)
    q[j] = std::uniform_real_distribution<double>(kJointLower[j], kJointUpper[j])(rng);
  return q;
}

ArmAngles arm_of(const Joints& joints) {
  ArmAngles q;
  std::copy(joints.begin(), joints.begin() + kArmJoints, q.begin());
  return q;
}

const Layout kLayout = {{{0.5, 0.05, 0.3}, {0.45, -0.2, 0.0}, {0.6, 0.22, 0.0}}};

// One Scene for all tests: loading costs more than the tests themselves.
Scene& shared_scene() {
  static Scene scene(default_scene_path());
  return scene;
}

TEST(Scene, TcpMatchesFrankaDhTable) {
  Scene& scene = shared_scene();
  scene.reset(kLayout);
  std::mt19937_64 rng(7);
  std::vector<ArmAngles> postures = {kHomeArm};
  for (int i = 0; i < 8; ++i) postures.push_back(random_arm(rng));
  double worst_position = 0, worst_angle = 0;
  for (const ArmAngles& q : postures) {
    for (int j = 0; j < kArmJoints; ++j) scene.data()->qpos[scene.arm_qpos_address()[j]] = q[j];
    mj_kinematics(scene.model(), scene.data());
    const Pose expected = franka_tcp(q);
    const double position = (scene.tcp_position() - expected.translation()).norm();
    const double angle = angle_between(scene.tcp_rotation(), expected.rotation());
    EXPECT_LT(position, 1e-3);
    EXPECT_LT(angle, 1e-3);
    worst_position = std::max(worst_position, position);
    worst_angle = std::max(worst_angle, angle);
  }
  std::printf("FK vs DH over %zu postures: worst %.2e m, %.2e rad\n", postures.size(),
              worst_position, worst_angle);
  // The published home TCP.
  scene.reset(kLayout);
  EXPECT_LT((scene.tcp_position() - Eigen::Vector3d(0.5545, 0, 0.5211)).norm(), 1e-3);
}

TEST(Scene, ResetPlacesCubesAtRestOnTheTable) {
  Scene& scene = shared_scene();
  scene.reset(kLayout);
  for (int c = 0; c < kCubes; ++c) {
    const CubeColour colour = static_cast<CubeColour>(c);
    const Eigen::Vector3d p = scene.cube_position(colour);
    EXPECT_NEAR(p.x(), kLayout[c].x, 1e-4);
    EXPECT_NEAR(p.y(), kLayout[c].y, 1e-4);
    EXPECT_NEAR(p.z(), kCubeHalfSize, 5e-4);
    EXPECT_NEAR(gripper_yaw(scene.cube_rotation(colour)), kLayout[c].yaw, 1e-3);
    EXPECT_LT(scene.cube_velocity(colour).norm(), 0.01);
    EXPECT_TRUE(scene.touches(colour, scene.body_id("table")));
    EXPECT_FALSE(scene.grasped(colour));
  }
  const Joints q = scene.joints();
  for (int j = 0; j < kArmJoints; ++j) EXPECT_NEAR(q[j], kHomeArm[j], 1e-3);
  EXPECT_NEAR(q[kArmJoints], kGripperOpen, 1e-3);

  // Resting cubes stay put: stiff contacts must not make them jitter or creep.
  const Eigen::Vector3d red_before = scene.cube_position(CubeColour::Red);
  for (int i = 0; i < 20; ++i) scene.step_control();
  EXPECT_LT((scene.cube_position(CubeColour::Red) - red_before).norm(), 1e-4);
  EXPECT_LT(scene.cube_velocity(CubeColour::Red).norm(), 1e-3);

  Layout overlapping = kLayout;
  overlapping[1] = {kLayout[0].x + 0.03, kLayout[0].y, 0.0};
  EXPECT_THROW(scene.reset(overlapping), std::invalid_argument);
}

TEST(Scene, GravityCompensatedServosHoldTheirTargets) {
  Scene& scene = shared_scene();
  scene.reset(kLayout);
  for (int i = 0; i < 20; ++i) scene.step_control();
  EXPECT_LT((scene.tcp_position() - franka_tcp(kHomeArm).translation()).norm(), 5e-4);
}

TEST(Scene, JointLimitsHoldWhenTargetsLieBeyondThem) {
  Scene& scene = shared_scene();
  for (double side : {-1.0, 1.0}) {
    scene.reset(kLayout);
    Joints beyond;
    for (int j = 0; j < kJoints; ++j)
      beyond[j] = side < 0 ? kJointLower[j] - 0.5 : kJointUpper[j] + 0.5;
    const Joints applied = scene.set_targets(beyond);
    for (int j = 0; j < kJoints; ++j)
      EXPECT_DOUBLE_EQ(applied[j], side < 0 ? kJointLower[j] : kJointUpper[j]);
    for (int i = 0; i < 30; ++i) scene.step_control();
    const Joints q = scene.joints();
    for (int j = 0; j < kJoints; ++j) {
      const double tolerance = j < kArmJoints ? 0.01 : 0.001;
      EXPECT_GE(q[j], kJointLower[j] - tolerance) << "joint " << j + 1;
      EXPECT_LE(q[j], kJointUpper[j] + tolerance) << "joint " << j + 1;
    }
  }
}

TEST(InverseKinematics, ReachesRandomTargetsAboveTheTable) {
  Scene& scene = shared_scene();
  scene.reset(kLayout);
  const Joints before = scene.joints();
  InverseKinematics ik(scene);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> x(0.3, 0.7), y(-0.25, 0.25), z(0.02, 0.35),
      yaw(M_PI / 2 - M_PI / 4, M_PI / 2 + M_PI / 4);
  int iterations = 0;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < 40; ++i) {
    const Eigen::Vector3d target(x(rng), y(rng), z(rng));
    const double target_yaw = yaw(rng);
    const IkResult r = ik.solve_down(target, target_yaw, kHomeArm);
    iterations = std::max(iterations, r.iterations);
    ASSERT_TRUE(r.converged) << "target " << target.transpose() << " yaw " << target_yaw << ": "
                             << r.position_error << " m, " << r.rotation_error << " rad";
    const Pose reached = franka_tcp(r.angles);
    EXPECT_LT((reached.translation() - target).norm(), 1e-3);
    EXPECT_LT(angle_between(reached.rotation(), gripper_down_rotation(target_yaw)), 1e-3);
    for (int j = 0; j < kArmJoints; ++j) {
      EXPECT_GE(r.angles[j], kJointLower[j]);
      EXPECT_LE(r.angles[j], kJointUpper[j]);
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("IK: 40 random targets, at most %d iterations, %.0f us per solve\n", iterations,
              1e6 * seconds / 40);
  EXPECT_EQ(scene.joints(), before);  // the scene's state is untouched
}

// Moves the TCP along a straight line to `goal` in `steps` control steps, solving the IK at each.
void move_tcp(Scene& scene, InverseKinematics& ik, const Eigen::Vector3d& goal, double yaw,
              int steps, double gripper) {
  const Eigen::Vector3d start = scene.tcp_position();
  ArmAngles seed = arm_of(scene.targets());
  for (int i = 1; i <= steps; ++i) {
    const IkResult r = ik.solve_down(start + (goal - start) * i / steps, yaw, seed);
    seed = r.angles;
    Joints targets;
    std::copy(seed.begin(), seed.end(), targets.begin());
    targets[kArmJoints] = gripper;
    scene.set_targets(targets);
    scene.step_control();
  }
}

// The cube's position in the TCP frame.
Eigen::Vector3d cube_in_hand(const Scene& scene, CubeColour c) {
  return scene.tcp_rotation().transpose() * (scene.cube_position(c) - scene.tcp_position());
}

TEST(Scene, GraspedCubeDoesNotSlipWhileShaken) {
  Scene& scene = shared_scene();
  scene.reset(kLayout);
  InverseKinematics ik(scene);
  const CubeColour red = CubeColour::Red;
  const Eigen::Vector3d cube = scene.cube_position(red);
  const double yaw = nearest_grasp_yaw(kLayout[0].yaw, M_PI / 2);

  move_tcp(scene, ik, cube + Eigen::Vector3d(0, 0, 0.1), yaw, 15, kGripperOpen);
  move_tcp(scene, ik, cube, yaw, 10, kGripperOpen);
  move_tcp(scene, ik, cube, yaw, 5, kGripperOpen);  // the servos lag about 0.1 s behind
  move_tcp(scene, ik, cube, yaw, 10, 0.0);          // close
  ASSERT_TRUE(scene.grasped(red));
  const Eigen::Vector3d lifted = cube + Eigen::Vector3d(0, 0, 0.1);
  move_tcp(scene, ik, lifted, yaw, 10, 0.0);
  move_tcp(scene, ik, lifted, yaw, 5, 0.0);
  ASSERT_TRUE(scene.grasped(red));
  EXPECT_GT(scene.cube_position(red).z(), kCubeHalfSize + 0.09);

  // Squeeze and sinking of the pads, measured in the air where only the hand holds the cube.
  const double squeeze[2] = {scene.pad_force(red, 0), scene.pad_force(red, 1)};
  const int cube_body = scene.cube_body(red);
  double penetration = 0;
  for (int i = 0; i < scene.data()->ncon; ++i) {
    const mjContact& contact = scene.data()->contact[i];
    if (scene.model()->geom_bodyid[contact.geom1] == cube_body ||
        scene.model()->geom_bodyid[contact.geom2] == cube_body)
      penetration = std::max(penetration, -contact.dist);
  }

  // +-10 cm at 1.5 Hz in x and 1 Hz in y for 2 s, new targets at the control rate: peaks of
  // about 9 m/s^2, within the real arm's 13 m/s^2 (at 2 Hz the slip is 1.6 mm).
  const Eigen::Vector3d held = cube_in_hand(scene, red);
  double slip = 0, travel = 0;
  Eigen::Vector3d previous = scene.tcp_position();
  ArmAngles seed = arm_of(scene.targets());
  for (int i = 1; i <= 20; ++i) {
    const double t = i * kControlPeriod;
    const Eigen::Vector3d goal =
        lifted + 0.1 * Eigen::Vector3d(std::sin(2 * M_PI * 1.5 * t), std::sin(2 * M_PI * t), 0);
    const IkResult r = ik.solve_down(goal, yaw, seed);
    seed = r.angles;
    Joints targets;
    std::copy(seed.begin(), seed.end(), targets.begin());
    targets[kArmJoints] = 0.0;
    scene.set_targets(targets);
    scene.step_control();
    slip = std::max(slip, (cube_in_hand(scene, red) - held).norm());
    travel += (scene.tcp_position() - previous).norm();
    previous = scene.tcp_position();
  }
  const double final_slip = (cube_in_hand(scene, red) - held).norm();
  std::printf(
      "grasp: squeeze %.1f N / %.1f N per pad, penetration %.2f mm; shaken TCP travel %.2f m; "
      "slip max %.3f mm, final %.3f mm\n",
      squeeze[0], squeeze[1], 1e3 * penetration, travel, 1e3 * slip, 1e3 * final_slip);
  EXPECT_TRUE(scene.grasped(red));
  EXPECT_LT(slip, 2e-3);
  EXPECT_GT(travel, 0.5);  // the hand really moved
  EXPECT_GT(squeeze[0], 20.0);
  EXPECT_LT(penetration, 2e-3);
}

TEST(Scene, ControlStepCost) {
  Scene& scene = shared_scene();
  scene.reset(kLayout);
  const int steps = 50;
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < steps; ++i) scene.step_control();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("one control step (%d physics steps): %.3f ms\n", scene.physics_steps_per_control(),
              1e3 * seconds / steps);
  EXPECT_EQ(scene.physics_steps_per_control(), 50);
}

TEST(Scene, MissingFileThrowsNamingIt) {
  try {
    Scene scene("/nonexistent/panda_scene.xml");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("/nonexistent/panda_scene.xml"), std::string::npos) << message;
    EXPECT_NE(message.find("cannot load"), std::string::npos) << message;
  }
}

}  // namespace
}  // namespace slv::sim
