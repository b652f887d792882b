#include "ik.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace slv::sim {
namespace {

using Matrix3Row = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
using Vector7 = Eigen::Matrix<double, kArmJoints, 1>;
using Vector6 = Eigen::Matrix<double, 6, 1>;
using Matrix67 = Eigen::Matrix<double, 6, kArmJoints>;
using Matrix66 = Eigen::Matrix<double, 6, 6>;

// The rotation vector (world frame) that takes `current` to `target`.
Eigen::Vector3d rotation_error(const Eigen::Matrix3d& target, const Eigen::Matrix3d& current) {
  const Eigen::AngleAxisd turn(target * current.transpose());
  return turn.angle() * turn.axis();
}

// One damped-least-squares step, dq = J^T (J J^T + lambda^2 I)^-1 e, plus `pull` projected into
// J's null space. The projection uses a near-exact pseudo-inverse (regularised only enough to
// stay finite at singularities): through the damped one the pull would leave a bias of order
// lambda^2 in the reached pose.
Vector7 dls_step(const Matrix67& jac, const Vector6& error, double lambda, const Vector7& pull) {
  const Matrix66 jjt = jac * jac.transpose();
  const Vector7 step =
      jac.transpose() * (jjt + lambda * lambda * Matrix66::Identity()).ldlt().solve(error);
  const Vector7 in_range =
      jac.transpose() * (jjt + 1e-9 * Matrix66::Identity()).ldlt().solve(jac * pull);
  return step + pull - in_range;
}

}  // namespace

Eigen::Matrix3d gripper_down_rotation(double yaw) {
  const double c = std::cos(yaw), s = std::sin(yaw);
  Eigen::Matrix3d r;
  r << c, s, 0,  //
      s, -c, 0,  //
      0, 0, -1;
  return r;
}

double gripper_yaw(const Eigen::Matrix3d& tcp_rotation) {
  return std::atan2(tcp_rotation(1, 0), tcp_rotation(0, 0));
}

double nearest_grasp_yaw(double cube_yaw, double reference_yaw) {
  const double quarter = M_PI / 2;
  return cube_yaw + quarter * std::round((reference_yaw - cube_yaw) / quarter);
}

InverseKinematics::InverseKinematics(const Scene& scene, const IkOptions& options)
    : model_(scene.model()),
      scratch_(mj_makeData(scene.model())),
      options_(options),
      site_(scene.tcp_site()),
      qpos_address_(scene.arm_qpos_address()),
      dof_address_(scene.arm_dof_address()),
      site_jacobian_(6, scene.model()->nv) {
  if (!scratch_) throw std::runtime_error("cannot allocate MuJoCo data for the IK");
  for (int j = 0; j < kArmJoints; ++j) {
    lower_[j] = kJointLower[j];
    upper_[j] = kJointUpper[j];
  }
  // Fingers and cubes do not move the TCP; any valid state of them will do.
  mju_copy(scratch_->qpos, model_->qpos0, model_->nq);
}

void InverseKinematics::set_arm(const ArmAngles& angles) {
  for (int j = 0; j < kArmJoints; ++j) scratch_->qpos[qpos_address_[j]] = angles[j];
  // Poses, then the CoM-based frames that mj_jacSite needs.
  mj_kinematics(model_, scratch_.get());
  mj_comPos(model_, scratch_.get());
}

void InverseKinematics::tcp_pose(const ArmAngles& angles, Eigen::Vector3d* position,
                                 Eigen::Matrix3d* rotation) {
  set_arm(angles);
  if (position) *position = Eigen::Map<const Eigen::Vector3d>(scratch_->site_xpos + 3 * site_);
  if (rotation) *rotation = Eigen::Map<const Matrix3Row>(scratch_->site_xmat + 9 * site_);
}

IkResult InverseKinematics::solve(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation,
                                  const ArmAngles& seed) {
  IkResult result = iterate(position, rotation, seed);
  if (result.converged || seed == kHomeArm) return result;
  IkResult from_home = iterate(position, rotation, kHomeArm);
  from_home.iterations += result.iterations;
  // Convergence first, then the smaller position error.
  const bool home_better = from_home.converged != result.converged
                               ? from_home.converged
                               : from_home.position_error < result.position_error;
  return home_better ? from_home : result;
}

IkResult InverseKinematics::iterate(const Eigen::Vector3d& position,
                                    const Eigen::Matrix3d& rotation, const ArmAngles& seed) {
  const int nv = model_->nv;
  Vector7 q, home;
  for (int j = 0; j < kArmJoints; ++j) {
    q[j] = std::clamp(seed[j], lower_[j], upper_[j]);
    home[j] = kHomeArm[j];
  }
  IkResult result;
  for (int it = 0;; ++it) {
    ArmAngles angles;
    for (int j = 0; j < kArmJoints; ++j) angles[j] = q[j];
    Eigen::Vector3d reached;
    Eigen::Matrix3d orientation;
    tcp_pose(angles, &reached, &orientation);
    Vector6 error;
    error << position - reached, rotation_error(rotation, orientation);

    result.angles = angles;
    result.position_error = error.head<3>().norm();
    result.rotation_error = error.tail<3>().norm();
    result.iterations = it;
    result.converged = result.position_error <= options_.position_tolerance &&
                       result.rotation_error <= options_.rotation_tolerance;
    if (result.converged || it == options_.max_iterations) return result;

    // mj_jacSite writes two row-major 3 x nv blocks: translation, then rotation.
    double* rows = site_jacobian_.data();
    mj_jacSite(model_, scratch_.get(), rows, rows + 3 * nv, site_);
    Matrix67 jac;
    for (int j = 0; j < kArmJoints; ++j) jac.col(j) = site_jacobian_.col(dof_address_[j]);
    Vector7 step = dls_step(jac, error, options_.damping, options_.null_space_gain * (home - q));
    const double norm = step.norm();
    if (norm > options_.max_step) step *= options_.max_step / norm;
    q += step;
    for (int j = 0; j < kArmJoints; ++j) q[j] = std::clamp(q[j], lower_[j], upper_[j]);
  }
}

}  // namespace slv::sim
