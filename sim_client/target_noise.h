// Noise on the expert's arm targets while recording (`slv-sim collect --target-noise`), so that the
// demonstrations also show the way back to the plan from poses beside it (noise injection into the
// demonstrator, DART: Laskey et al. 2017). A learned policy drifts off the demonstrated paths, and
// without such data it is only ever shown the paths themselves.
//
// The recorded joints are measured ones, so they carry the noise's effect: the model, fitted to
// their mean, learns the expert's clean move plus a pull back to the plan, since the offset a pose
// shows decays by kCorrelation a step on average. The noise is correlated over steps (first-order
// autoregressive), so that the arm stays off the plan for a while as a drifting policy does, rather
// than shaking about it: independent noise at 10 Hz is mostly smoothed away by the servo.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <optional>
#include <random>

#include "policy.h"
#include "scene.h"

namespace slv::sim {

class TargetNoise {
 public:
  // Per 10 Hz step: a time constant of about 4.5 steps (0.45 s), near a demonstration segment's.
  static constexpr double kCorrelation = 0.8;

  // `sigma_rad`: the noise's standard deviation on each arm joint once it has settled; it starts
  // at zero, so that every demonstration begins at the plan.
  TargetNoise(double sigma_rad, uint64_t seed) : sigma_(sigma_rad), rng_(seed) {}

  // The arm's targets with the noise of this step added, within the joint limits; the gripper's
  // command is left as it is (open or closed, the expert's own).
  Joints apply(Joints targets) {
    const double innovation = sigma_ * std::sqrt(1 - kCorrelation * kCorrelation);
    for (int j = 0; j < kArmJoints; ++j) {
      offset_[j] = kCorrelation * offset_[j] + innovation * standard_normal_(rng_);
      targets[j] = std::clamp(targets[j] + offset_[j], kJointLower[j], kJointUpper[j]);
    }
    return targets;
  }

 private:
  double sigma_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> standard_normal_;
  std::array<double, kArmJoints> offset_{};
};

// A policy whose arm targets get a TargetNoise of their own in each episode, seeded from the
// episode's variation seed, so that a retried demonstration (a new seed) also gets new noise.
class NoisyTargetsPolicy : public Policy {
 public:
  NoisyTargetsPolicy(Policy& inner, double sigma_rad) : inner_(inner), sigma_(sigma_rad) {}
  void begin(const EpisodeSpec& spec, const Observation& first) override {
    noise_.emplace(sigma_, spec.seed ^ 0x6e6f697365ull);
    inner_.begin(spec, first);
  }
  Joints act(const Observation& now) override { return noise_->apply(inner_.act(now)); }
  nlohmann::json report() const override { return inner_.report(); }

 private:
  Policy& inner_;
  double sigma_;
  std::optional<TargetNoise> noise_;
};

}  // namespace slv::sim
