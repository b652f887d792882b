// What drives the robot in an episode. The runner calls begin() once after
// resetting the scene, then act() at every 10 Hz control step with what the
// robot sees and feels; act() returns the joint targets for the next step.
// The scripted expert below plans from the scene's ground truth; a learned
// policy (the HTTP client of the server) uses only the image and the joints.
#pragma once

#include <algorithm>
#include <memory>
#include <nlohmann/json.hpp>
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

// The median, the largest and the count of per-step times (ms), as policies report them.
inline nlohmann::json step_times_json(std::vector<double> ms) {
  if (ms.empty()) return nullptr;
  std::sort(ms.begin(), ms.end());
  return {{"median", ms[ms.size() / 2]}, {"max", ms.back()}, {"steps", ms.size()}};
}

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
