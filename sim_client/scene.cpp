#include "scene.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#ifndef SLV_SIM_ASSETS_DIR
#error "SLV_SIM_ASSETS_DIR must name the folder holding panda_scene.xml"
#endif

namespace slv::sim {
namespace {

constexpr const char* kArmJointNames[kArmJoints] = {"joint1", "joint2", "joint3", "joint4",
                                                    "joint5", "joint6", "joint7"};
constexpr const char* kCubeBodyNames[kCubes] = {"red_cube", "green_cube", "blue_cube"};
// Long enough for the cubes to sink into their resting contacts, short enough not to matter.
constexpr int kSettleSteps = 10;

int require_id(const mjModel* m, mjtObj type, const std::string& name, const char* what) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw std::runtime_error(std::string("scene has no ") + what + " \"" + name + "\"");
  return id;
}

// Whether two squares of half-size h on the table overlap: separating-axis test over the four
// edge normals.
bool cubes_overlap(const CubePlacement& a, const CubePlacement& b, double h) {
  const Eigen::Vector2d d(b.x - a.x, b.y - a.y);
  const Eigen::Vector2d ea(std::cos(a.yaw), std::sin(a.yaw)), eb(std::cos(b.yaw), std::sin(b.yaw));
  const Eigen::Vector2d axes[4] = {ea, {-ea.y(), ea.x()}, eb, {-eb.y(), eb.x()}};
  auto radius = [h](const Eigen::Vector2d& u, const Eigen::Vector2d& e) {
    return h * (std::abs(u.dot(e)) + std::abs(u.x() * -e.y() + u.y() * e.x()));
  };
  for (const Eigen::Vector2d& u : axes)
    if (std::abs(d.dot(u)) >= radius(u, ea) + radius(u, eb)) return false;
  return true;
}

}  // namespace

std::string default_scene_path() {
  return SLV_SIM_ASSETS_DIR "/panda_scene.xml";
}

Scene::Scene(const std::string& mjcf_path) {
  char error[1024] = "";
  model_.reset(mj_loadXML(mjcf_path.c_str(), nullptr, error, sizeof(error)));
  if (!model_) {
    throw std::runtime_error("cannot load MuJoCo scene \"" + mjcf_path +
                             "\": " + (error[0] ? error : "unknown error"));
  }
  data_.reset(mj_makeData(model_.get()));
  if (!data_) throw std::runtime_error("cannot allocate MuJoCo data for \"" + mjcf_path + "\"");
  look_up_names();
  steps_per_control_ = std::max(1, static_cast<int>(std::lround(kControlPeriod / timestep())));
  jacobian_.assign(3 * model_->nv, 0.0);

  Layout keyframe_layout;
  for (int c = 0; c < kCubes; ++c) {
    const mjtNum* q = model_->key_qpos + home_key_ * model_->nq + cube_qpos_[c];
    keyframe_layout[c] = {q[0], q[1], 2 * std::atan2(q[6], q[3])};
  }
  reset(keyframe_layout);
}

void Scene::look_up_names() {
  const mjModel* m = model_.get();
  home_key_ = require_id(m, mjOBJ_KEY, "home", "keyframe");
  tcp_site_ = require_id(m, mjOBJ_SITE, "tcp", "site");
  hand_body_ = require_id(m, mjOBJ_BODY, "hand", "body");
  robot_root_ = require_id(m, mjOBJ_BODY, "link0", "body");
  for (int j = 0; j < kArmJoints; ++j) {
    const int id = require_id(m, mjOBJ_JOINT, kArmJointNames[j], "joint");
    arm_qpos_[j] = m->jnt_qposadr[id];
    arm_dof_[j] = m->jnt_dofadr[id];
    actuator_[j] = require_id(m, mjOBJ_ACTUATOR, "actuator" + std::to_string(j + 1), "actuator");
  }
  actuator_[kArmJoints] = require_id(m, mjOBJ_ACTUATOR, "gripper", "actuator");
  const char* finger_joints[2] = {"finger_joint1", "finger_joint2"};
  const char* fingers[2] = {"left_finger", "right_finger"};
  const char* pads[2] = {"left_pad", "right_pad"};
  for (int f = 0; f < 2; ++f) {
    finger_qpos_[f] = m->jnt_qposadr[require_id(m, mjOBJ_JOINT, finger_joints[f], "joint")];
    finger_body_[f] = require_id(m, mjOBJ_BODY, fingers[f], "body");
    pad_geom_[f] = require_id(m, mjOBJ_GEOM, pads[f], "geom");
  }
  for (int c = 0; c < kCubes; ++c) {
    const int body = require_id(m, mjOBJ_BODY, kCubeBodyNames[c], "body");
    const int joint = m->body_jntadr[body];
    if (m->body_jntnum[body] != 1 || m->jnt_type[joint] != mjJNT_FREE)
      throw std::runtime_error(std::string("scene body \"") + kCubeBodyNames[c] +
                               "\" needs exactly one free joint");
    cube_body_[c] = body;
    cube_qpos_[c] = m->jnt_qposadr[joint];
    cube_dof_[c] = m->jnt_dofadr[joint];
  }
}

void Scene::reset(const Layout& layout) {
  for (int a = 0; a < kCubes; ++a)
    for (int b = a + 1; b < kCubes; ++b)
      if (cubes_overlap(layout[a], layout[b], kCubeHalfSize))
        throw std::invalid_argument(std::string("the ") + colour_name(CubeColour(a)) + " and " +
                                    colour_name(CubeColour(b)) + " cubes would overlap");
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  mj_resetDataKeyframe(m, d, home_key_);
  for (int c = 0; c < kCubes; ++c) {
    mjtNum* q = d->qpos + cube_qpos_[c];
    q[0] = layout[c].x;
    q[1] = layout[c].y;
    q[2] = kCubeHalfSize;
    q[3] = std::cos(layout[c].yaw / 2);
    q[4] = q[5] = 0;
    q[6] = std::sin(layout[c].yaw / 2);
  }
  mju_zero(d->qvel, m->nv);
  Joints home;
  std::copy(kHomeArm.begin(), kHomeArm.end(), home.begin());
  home[kArmJoints] = kGripperOpen;
  set_targets(home);
  mj_forward(m, d);
  step_physics(kSettleSteps);
  d->time = 0;
}

Joints Scene::set_targets(const Joints& targets) {
  for (int i = 0; i < kJoints; ++i) {
    const mjtNum* range = model_->actuator_ctrlrange + 2 * actuator_[i];
    targets_[i] = std::clamp(targets[i], range[0], range[1]);
    data_->ctrl[actuator_[i]] = targets_[i];
  }
  return targets_;
}

void Scene::step_control() {
  step_physics(steps_per_control_);
}

void Scene::step_physics(int steps) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  for (int s = 0; s < steps; ++s) {
    // Split so that gravity compensation sees the kinematics of the state being stepped.
    mj_step1(m, d);
    compensate_gravity();
    mj_step2(m, d);
  }
  // mj_step leaves poses and contacts of the state before its last integration.
  mj_forward(m, d);
}

// Franka's controller cancels the arm's own weight, so a joint servo reaches its target instead
// of sagging (about 7 mm at the TCP in the home posture without this). A held object's weight is
// not compensated, as on the real robot without a configured payload.
void Scene::compensate_gravity() {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  for (int j = 0; j < kArmJoints; ++j) d->qfrc_applied[arm_dof_[j]] = 0;
  for (int b = robot_root_ + 1; b < m->nbody; ++b) {
    if (m->body_rootid[b] != robot_root_) continue;
    mj_jacBodyCom(m, d, jacobian_.data(), nullptr, b);
    for (int j = 0; j < kArmJoints; ++j) {
      const int dof = arm_dof_[j];
      double torque = 0;
      for (int k = 0; k < 3; ++k) torque -= jacobian_[k * m->nv + dof] * m->opt.gravity[k];
      d->qfrc_applied[dof] += m->body_mass[b] * torque;
    }
  }
}

void Scene::forward() {
  mj_forward(model_.get(), data_.get());
}

Joints Scene::joints() const {
  Joints q;
  for (int j = 0; j < kArmJoints; ++j) q[j] = data_->qpos[arm_qpos_[j]];
  q[kArmJoints] = 0.5 * (data_->qpos[finger_qpos_[0]] + data_->qpos[finger_qpos_[1]]);
  return q;
}

Eigen::Vector3d Scene::tcp_position() const {
  return Eigen::Map<const Eigen::Vector3d>(data_->site_xpos + 3 * tcp_site_);
}

Eigen::Matrix3d Scene::tcp_rotation() const {
  // MuJoCo stores 3x3 matrices row-major.
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data_->site_xmat +
                                                                        9 * tcp_site_);
}

Eigen::Vector3d Scene::cube_position(CubeColour c) const {
  return Eigen::Map<const Eigen::Vector3d>(data_->xpos + 3 * cube_body(c));
}

Eigen::Matrix3d Scene::cube_rotation(CubeColour c) const {
  return Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(data_->xmat +
                                                                        9 * cube_body(c));
}

// A free joint's velocity is linear in the world frame, then angular in the body frame.
Eigen::Vector3d Scene::cube_velocity(CubeColour c) const {
  return Eigen::Map<const Eigen::Vector3d>(data_->qvel + cube_dof_[static_cast<int>(c)]);
}

Eigen::Vector3d Scene::cube_angular_velocity(CubeColour c) const {
  return cube_rotation(c) *
         Eigen::Map<const Eigen::Vector3d>(data_->qvel + cube_dof_[static_cast<int>(c)] + 3);
}

bool Scene::is_gripper_geom(int geom) const {
  const int body = model_->geom_bodyid[geom];
  return body == hand_body_ || body == finger_body_[0] || body == finger_body_[1];
}

bool Scene::grasped(CubeColour c) const {
  bool pad_touches[2] = {false, false};
  const int cube = cube_body(c);
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& con = data_->contact[i];
    for (int side = 0; side < 2; ++side) {
      const int mine = side ? con.geom2 : con.geom1, other = side ? con.geom1 : con.geom2;
      if (model_->geom_bodyid[mine] != cube) continue;
      if (other == pad_geom_[0]) pad_touches[0] = true;
      if (other == pad_geom_[1]) pad_touches[1] = true;
    }
  }
  return pad_touches[0] && pad_touches[1];
}

bool Scene::touches_gripper(CubeColour c) const {
  const int cube = cube_body(c);
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& con = data_->contact[i];
    const int b1 = model_->geom_bodyid[con.geom1], b2 = model_->geom_bodyid[con.geom2];
    if ((b1 == cube && is_gripper_geom(con.geom2)) || (b2 == cube && is_gripper_geom(con.geom1)))
      return true;
  }
  return false;
}

bool Scene::touches(CubeColour c, int body) const {
  const int cube = cube_body(c);
  for (int i = 0; i < data_->ncon; ++i) {
    const int b1 = model_->geom_bodyid[data_->contact[i].geom1];
    const int b2 = model_->geom_bodyid[data_->contact[i].geom2];
    if ((b1 == cube && b2 == body) || (b2 == cube && b1 == body)) return true;
  }
  return false;
}

double Scene::pad_force(CubeColour c, int finger) const {
  const int cube = cube_body(c), pad = pad_geom_.at(finger);
  double total = 0;
  for (int i = 0; i < data_->ncon; ++i) {
    const mjContact& con = data_->contact[i];
    const bool pair = (con.geom1 == pad && model_->geom_bodyid[con.geom2] == cube) ||
                      (con.geom2 == pad && model_->geom_bodyid[con.geom1] == cube);
    if (!pair) continue;
    mjtNum force[6];
    mj_contactForce(model_.get(), data_.get(), i, force);
    total += force[0];  // normal component, in the contact frame
  }
  return total;
}

WorldState Scene::world_state() const {
  WorldState w;
  for (int i = 0; i < kCubes; ++i) {
    const CubeColour c = static_cast<CubeColour>(i);
    CubeState& s = w[c];
    s.position = cube_position(c);
    s.rotation = cube_rotation(c);
    s.velocity = cube_velocity(c);
    s.angular_velocity = cube_angular_velocity(c);
    s.grasped = grasped(c);
    s.touches_gripper = touches_gripper(c);
  }
  return w;
}

int Scene::body_id(const std::string& name) const {
  const int id = mj_name2id(model_.get(), mjOBJ_BODY, name.c_str());
  if (id < 0) throw std::invalid_argument("scene has no body \"" + name + "\"");
  return id;
}

}  // namespace slv::sim
