// What drives the robot in an episode. The runner calls begin() once after
// resetting the scene, then act() at every 10 Hz control step with what the
// robot sees and feels; act() returns the joint targets for the next step.
// The scripted expert below plans from the scene's ground truth; a learned
// policy (the HTTP client of the server) uses only the image and the joints.
#pragma once

#include <algorithm>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "demonstrator.h"
#include "episode_spec.h"
#include "renderer.h"
#include "scene.h"

namespace slv::sim {

struct Observation {
  int step = 0;        // control steps done before this one
  Joints joints{};     // measured arm angles (rad) and finger opening (m)
  const Image* image;  // the front camera at the model's size
  const Scene* scene;  // ground truth: only the scripted expert may read it
};

class Policy {
 public:
  virtual ~Policy() = default;
  virtual void begin(const EpisodeSpec& spec, const Observation& first) = 0;
  virtual Joints act(const Observation& now) = 0;
  // Fields the policy adds to the episode's result (for example the SLV and
  // the error regression's losses); empty by default.
  virtual nlohmann::json report() const { return nlohmann::json::object(); }
};

// The median of a non-empty list: the mean of the two middle values when their count is even.
inline double median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

// The median, the largest and the count of per-step times (ms), as policies report them.
inline nlohmann::json step_times_json(const std::vector<double>& ms) {
  if (ms.empty()) return nullptr;
  return {{"median", median(ms)},
          {"max", *std::max_element(ms.begin(), ms.end())},
          {"steps", ms.size()}};
}

// How a learned policy drives the gripper, as EIPL's robosuite control does. The model predicts
// the next *measured* joints, and a hand closed on a cube measures the cube's half width however
// hard it squeezes: sent as the target, a predicted opening squeezes only by its own error, and the
// hand drifts open as the prediction follows the measurement (traced on a training layout: from 18
// to 26 mm over 200 steps of a Lift, and the cube slipped). So the prediction is read as closed or
// open, with hysteresis, and the command is the demonstrator's: fully closed (0) or fully open.
// The model is then given its own last predicted opening in place of the measured one, since the
// measured opening no longer follows the prediction (a hand told to stay closed measures the cube
// while the model begins to open it, and would never see it open).
class GripperLoop {
 public:
  // Closed once the prediction falls 70 % of the way from open to a hand closed on a cube (26 mm),
  // open again once it rises back within 30 % of open (34 mm).
  static constexpr double kCloseBelow = kGripperOpen - 0.7 * (kGripperOpen - kCubeHalfSize);
  static constexpr double kOpenAbove = kGripperOpen - 0.3 * (kGripperOpen - kCubeHalfSize);

  // The joints the model is given: the measured ones, with the model's last predicted opening.
  Joints model_input(Joints measured) const {
    if (predicted_) measured[kArmJoints] = *predicted_;
    return measured;
  }
  // The targets sent from the model's prediction: the arm's as predicted, the gripper's command.
  Joints targets(Joints predicted) {
    predicted_ = predicted[kArmJoints];
    if (*predicted_ < kCloseBelow) closed_ = true;
    if (*predicted_ > kOpenAbove) closed_ = false;
    predicted[kArmJoints] = closed_ ? 0.0 : kGripperOpen;
    return predicted;
  }
  void reset() { *this = GripperLoop(); }  // an episode starts with the hand open, as measured

 private:
  std::optional<double> predicted_;
  bool closed_ = false;
};

// The scripted demonstrator as a policy (`--policy expert`).
class ExpertPolicy : public Policy {
 public:
  void begin(const EpisodeSpec& spec, const Observation& first) override {
    demonstrator_ = std::make_unique<Demonstrator>(*first.scene, spec.goal, spec.seed);
  }
  Joints act(const Observation&) override { return demonstrator_->next(); }
  nlohmann::json report() const override {
    return {{"planned_steps", demonstrator_ ? demonstrator_->planned_steps() : 0}};
  }

 private:
  std::unique_ptr<Demonstrator> demonstrator_;
};

}  // namespace slv::sim
