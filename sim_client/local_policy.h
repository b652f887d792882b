// The learned policy in process (`slv-sim trace`): the server's Engine on a model bundle folder,
// with no HTTP in between, so an episode sees exactly what slv-server would compute for it.
// begin() runs the error regression on the first frame (Engine::regress), act() one control step
// (Engine::step), whose gripper target becomes a GripperLoop (policy.h) as over HTTP. With
// tracing on, the policy also keeps what each step saw and answered and the model's internals (the
// LSTM's top layer, the transformer's attention) for the analysis of the model (docs/report.md).
#pragma once

#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "policy.h"
#include "server/engine.h"

namespace slv::sim {

struct LocalPolicyOptions {
  int er_iterations = -1;  // -1: the bundle's default; 0: no regression (the SLV stays zero)
  bool trace = false;      // keep a TracedStep per step
  // Run each episode on the SLV its training sequence was given (BUNDLE/training_slvs.json, the
  // sequence the episode's id names, as `slv-sim specs --demonstrations` writes them) instead of
  // the regression's, which still runs: this separates what the motion can do from what the
  // regression finds.
  bool training_slvs = false;
};

// One control step as the model saw and answered it.
struct TracedStep {
  Joints joints{};              // measured before the step (the model gets them within bounds)
  server::StepResult result;    // joint targets, encoded and predicted points (pixels)
  std::vector<float> lstm_h;    // the LSTM's top layer after the step
  server::StepTrace internals;  // the transformer's attention, [heads, tokens, tokens] per layer
};

class LocalPolicy : public Policy {
 public:
  // Loads the bundle; throws BundleError naming what is wrong with it.
  explicit LocalPolicy(const std::string& bundle_dir, LocalPolicyOptions options = {});

  void begin(const EpisodeSpec& spec, const Observation& first) override;
  Joints act(const Observation& now) override;
  // As HttpPolicy's: the regression in the server's answer form (SLV, loss per iteration, decoded
  // instruction, attention points, mask rule, model version) and the steps' times.
  nlohmann::json report() const override;

  const server::Engine& engine() const { return *engine_; }
  const server::RegressResult& regression() const { return regression_; }
  // The SLV the episode runs on: the regression's, or with training_slvs its sequence's.
  const std::vector<float>& episode_slv() const { return state_.slv; }
  const LocalPolicyOptions& options() const { return options_; }
  // The episode's steps so far, with tracing on (else empty).
  const std::vector<TracedStep>& steps() const { return steps_; }

 private:
  LocalPolicyOptions options_;
  std::unique_ptr<server::Engine> engine_;
  std::map<std::string, std::vector<float>> training_slvs_;  // by sequence id
  server::RegressResult regression_;
  server::EpisodeState state_;
  std::vector<TracedStep> steps_;
  std::vector<double> step_ms_;
  GripperLoop gripper_;
};

}  // namespace slv::sim
