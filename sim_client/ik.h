// Inverse kinematics of the Panda's TCP ("tcp" site) by damped least squares on MuJoCo's site
// Jacobian. It works on its own scratch mjData, so solving never disturbs the scene's state.
//
// The arm has one joint more than a pose needs; a small pull toward the home posture in the
// Jacobian's null space keeps the elbow where a person would expect it, and every iterate is
// clamped to the joint limits.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Dense>
#include <array>
#include <memory>

#include "scene.h"

namespace slv::sim {

using ArmAngles = std::array<double, kArmJoints>;

// The TCP orientation with the gripper pointing straight down (TCP z = world -z), turned by `yaw`
// about the world z axis: the TCP x axis is (cos yaw, sin yaw, 0) and the fingers close along
// its y axis, (sin yaw, -cos yaw, 0). A cube turned by yaw is gripped square at that yaw (or any
// multiple of 90 degrees more). The home posture is yaw = pi/2.
Eigen::Matrix3d gripper_down_rotation(double yaw);

// The yaw of a TCP rotation's x axis about the world z axis (meaningful when pointing down).
double gripper_yaw(const Eigen::Matrix3d& tcp_rotation);

// Of the yaws that grip a cube turned by `cube_yaw` square (cube_yaw + k * 90 degrees), the one
// closest to `reference_yaw`, so that the wrist turns as little as possible.
double nearest_grasp_yaw(double cube_yaw, double reference_yaw);

struct IkOptions {
  int max_iterations = 300;
  double position_tolerance = 1e-4;  // m
  double rotation_tolerance = 1e-3;  // rad
  // Damped least squares' lambda: calm steps near singularities, at some cost in speed.
  double damping = 0.02;
  double max_step = 0.2;          // rad, largest norm of one iteration's joint change
  double null_space_gain = 0.05;  // per iteration, the fraction of the way back to home
};

struct IkResult {
  ArmAngles angles{};
  double position_error = 0;  // m, |target - reached|
  double rotation_error = 0;  // rad, angle of the remaining rotation
  int iterations = 0;
  bool converged = false;  // both errors within the tolerances
};

class InverseKinematics {
 public:
  // Keeps a pointer to the scene's model, which must outlive this object.
  explicit InverseKinematics(const Scene& scene, const IkOptions& options = {});

  // Joint angles that put the TCP at `position` with `rotation`, starting from `seed` (usually
  // the measured arm angles). If that does not converge, tries again from the home posture and
  // returns the better of the two.
  IkResult solve(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation,
                 const ArmAngles& seed);
  // The same with the gripper pointing down at `yaw` (see gripper_down_rotation).
  IkResult solve_down(const Eigen::Vector3d& position, double yaw, const ArmAngles& seed) {
    return solve(position, gripper_down_rotation(yaw), seed);
  }

  // Forward kinematics on the scratch data: the TCP pose for `angles`.
  void tcp_pose(const ArmAngles& angles, Eigen::Vector3d* position, Eigen::Matrix3d* rotation);

  const IkOptions& options() const { return options_; }

 private:
  struct DataDeleter {
    void operator()(mjData* d) const { mj_deleteData(d); }
  };

  IkResult iterate(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation,
                   const ArmAngles& seed);
  void set_arm(const ArmAngles& angles);

  const mjModel* model_;
  std::unique_ptr<mjData, DataDeleter> scratch_;
  IkOptions options_;
  int site_;
  std::array<int, kArmJoints> qpos_address_;
  std::array<int, kArmJoints> dof_address_;
  std::array<double, kArmJoints> lower_, upper_;
  // 6 x nv, row-major as mj_jacSite writes it: translation rows, then rotation rows.
  Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor> site_jacobian_;
};

}  // namespace slv::sim
