// The simulated work cell (sim_client/assets/panda_scene.xml): a Franka Panda with a parallel
// gripper on a table, and three 4 cm cubes. Scene owns the MuJoCo model and state, applies the
// 10 Hz joint targets, and reads back what the tasks, the model and the demonstrator need.
//
// World frame: table top at z = 0, robot base at the origin facing +x. The robot's "joints" are
// an 8-vector: the 7 arm angles (rad) and the gripper opening as the travel of one finger (m,
// 0 closed ... 0.04 open; the hand opens to twice that).
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "layout.h"
#include "tasks.h"

namespace slv::sim {

constexpr int kArmJoints = 7;
constexpr int kJoints = kArmJoints + 1;  // arm angles + gripper opening
using Joints = std::array<double, kJoints>;

constexpr double kControlPeriod = 0.1;  // s, 10 Hz as in the paper
constexpr double kCubeHalfSize = 0.02;  // m, 4 cm edge
constexpr double kGripperOpen = 0.04;   // m per finger

// Bounds of the joint vector, the Franka limits (rad) and the finger travel (m); the model
// normalises joints with these.
constexpr Joints kJointLower = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973, 0.0};
constexpr Joints kJointUpper = {2.8973, 1.7628, 2.8973, -0.0698,
                                2.8973, 3.7525, 2.8973, kGripperOpen};

// Measured joints clamped to those bounds: fingers closed on nothing press past their travel by a
// few millimetres (the limit is soft), and a learned policy should see the joints as the model's
// bounds describe them.
inline Joints within_joint_limits(Joints j) {
  for (size_t i = 0; i < j.size(); ++i) j[i] = std::clamp(j[i], kJointLower[i], kJointUpper[i]);
  return j;
}

// The "home" keyframe's arm posture (Franka's ready pose: hand pointing down, TCP at
// (0.5545, 0, 0.5211)).
constexpr std::array<double, kArmJoints> kHomeArm = {0, 0, 0, -1.57079, 0, 1.57079, -0.7853};

// The assets folder of the build (SLV_SIM_ASSETS_DIR) + "/panda_scene.xml".
std::string default_scene_path();

class Scene {
 public:
  // Loads and checks the MJCF file: throws std::runtime_error with MuJoCo's message when it does
  // not load, or naming what is missing when it lacks a body, site, joint or keyframe Scene uses.
  explicit Scene(const std::string& mjcf_path = default_scene_path());
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;
  Scene(Scene&&) = default;
  Scene& operator=(Scene&&) = default;

  // The "home" keyframe with the cubes resting on the table at `layout` (indexed by CubeColour),
  // all velocities zero and the targets at home; then settles for a few physics steps. Throws
  // std::invalid_argument if two cubes would overlap.
  void reset(const Layout& layout);

  // Servo targets for the next control steps, clamped to the actuators' control ranges (which
  // are the joint ranges). Returns the targets as applied.
  Joints set_targets(const Joints& targets);
  const Joints& targets() const { return targets_; }
  // Advances the physics by one control period (kControlPeriod).
  void step_control();
  // Advances by `steps` physics steps (timestep() each) with the current targets. Like Franka's
  // controller, it cancels the arm's own weight (through qfrc_applied of the arm's joints, which
  // it overwrites), so the servos reach their targets instead of sagging by about 7 mm.
  void step_physics(int steps);
  // Recomputes everything derived from the state after an edit through data() (poses,
  // contacts), so the readers below see it.
  void forward();

  double time() const { return data_->time; }
  double timestep() const { return model_->opt.timestep; }
  int physics_steps_per_control() const { return steps_per_control_; }

  // Measured arm angles and finger opening (the mean of the two coupled fingers).
  Joints joints() const;
  // The Franka TCP: between the fingertips, 0.1034 m out of the hand along its z axis, which
  // points out of the palm. The fingers close along the TCP's y axis.
  Eigen::Vector3d tcp_position() const;
  Eigen::Matrix3d tcp_rotation() const;

  Eigen::Vector3d cube_position(CubeColour c) const;
  Eigen::Matrix3d cube_rotation(CubeColour c) const;
  Eigen::Vector3d cube_velocity(CubeColour c) const;          // linear, world frame
  Eigen::Vector3d cube_angular_velocity(CubeColour c) const;  // world frame

  // Both finger pads touch the cube.
  bool grasped(CubeColour c) const;
  // Any geom of the hand or the fingers touches the cube.
  bool touches_gripper(CubeColour c) const;
  // The cube touches a geom of the body with this id (e.g. body_id("table"), or another cube's).
  bool touches(CubeColour c, int body) const;
  bool touches(CubeColour c, CubeColour other) const { return touches(c, cube_body(other)); }
  // Total normal force (N) the pad of one finger (0 left, 1 right) presses on the cube with.
  double pad_force(CubeColour c, int finger) const;

  // Everything tasks.h judges, read from the current state.
  WorldState world_state() const;

  int body_id(const std::string& name) const;  // throws std::invalid_argument if unknown
  int cube_body(CubeColour c) const { return cube_body_[static_cast<int>(c)]; }
  int tcp_site() const { return tcp_site_; }
  // Address in qpos / qvel of each arm joint, for kinematics on other mjData of this model.
  const std::array<int, kArmJoints>& arm_qpos_address() const { return arm_qpos_; }
  const std::array<int, kArmJoints>& arm_dof_address() const { return arm_dof_; }

  // For the renderer and the inverse kinematics. Changes made through data() are seen by the
  // readers only after forward().
  const mjModel* model() const { return model_.get(); }
  mjData* data() { return data_.get(); }
  const mjData* data() const { return data_.get(); }

 private:
  struct ModelDeleter {
    void operator()(mjModel* m) const { mj_deleteModel(m); }
  };
  struct DataDeleter {
    void operator()(mjData* d) const { mj_deleteData(d); }
  };

  void look_up_names();
  void compensate_gravity();
  bool is_gripper_geom(int geom) const;

  std::unique_ptr<mjModel, ModelDeleter> model_;
  std::unique_ptr<mjData, DataDeleter> data_;
  Joints targets_{};
  int steps_per_control_ = 0;
  int home_key_ = -1;
  int tcp_site_ = -1;
  int hand_body_ = -1;
  int robot_root_ = -1;  // link0; the robot's moving bodies are its subtree
  std::array<int, kJoints> actuator_{};
  std::array<int, kArmJoints> arm_qpos_{};
  std::array<int, kArmJoints> arm_dof_{};
  std::array<int, 2> finger_qpos_{};
  std::array<int, 2> pad_geom_{};
  std::array<int, 2> finger_body_{};
  std::array<int, kCubes> cube_body_{};
  std::array<int, kCubes> cube_qpos_{};
  std::array<int, kCubes> cube_dof_{};
  std::vector<mjtNum> jacobian_;  // scratch for gravity compensation, 3 x nv
};

}  // namespace slv::sim
