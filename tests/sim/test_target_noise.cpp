// The expert's target noise for recording (target_noise.h): its size once settled, its correlation
// over steps, a start at zero, the gripper and the joint limits left alone, and the same noise
// from the same seed, also through the policy that wraps the expert.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "target_noise.h"

namespace slv::sim {
namespace {

constexpr Joints kMiddle = {0, 0, 0, -1.5, 0, 1.8, 0, kGripperOpen};

TEST(TargetNoise, SettlesAtItsSigmaCorrelatedOverSteps) {
  const double sigma = 0.02;
  TargetNoise noise(sigma, 7);
  std::vector<double> offsets;  // joint 1's, every step
  for (int step = 0; step < 20000; ++step) offsets.push_back(noise.apply(kMiddle)[0] - kMiddle[0]);
  double mean = 0, square = 0, lagged = 0;
  const size_t settled = 50, n = offsets.size() - settled;
  for (size_t t = settled; t < offsets.size(); ++t) {
    mean += offsets[t] / double(n);
    square += offsets[t] * offsets[t] / double(n);
    lagged += offsets[t] * offsets[t - 1] / double(n);
  }
  EXPECT_NEAR(mean, 0, 0.1 * sigma);
  EXPECT_NEAR(std::sqrt(square), sigma, 0.05 * sigma);
  EXPECT_NEAR(lagged / square, TargetNoise::kCorrelation, 0.02);
  // It starts at zero: the first step's offset is one innovation, 0.6 sigma in spread, not sigma.
  double first_square = 0;
  const int seeds = 4000;
  for (int seed = 0; seed < seeds; ++seed) {
    const double first = TargetNoise(sigma, seed).apply(kMiddle)[0] - kMiddle[0];
    first_square += first * first / seeds;
  }
  EXPECT_NEAR(std::sqrt(first_square), 0.6 * sigma, 0.05 * sigma);
  EXPECT_DOUBLE_EQ(TargetNoise(sigma, 7).apply(kMiddle)[0] - kMiddle[0], offsets[0]);
}

TEST(TargetNoise, MovesTheArmOnlyAndKeepsItWithinItsLimits) {
  TargetNoise noise(0.3, 1);
  Joints at_limits = kJointUpper;
  at_limits[kArmJoints] = 0;  // the gripper told to close
  std::array<bool, kArmJoints> moved{};
  for (int step = 0; step < 200; ++step) {
    const Joints j = noise.apply(at_limits);
    EXPECT_EQ(j[kArmJoints], 0) << "the gripper's command is the expert's";
    for (int i = 0; i < kArmJoints; ++i) {
      EXPECT_LE(j[i], kJointUpper[i]);
      EXPECT_GE(j[i], kJointLower[i]);
    }
    for (int i = 0; i < kArmJoints; ++i) moved[i] = moved[i] || j[i] < kJointUpper[i];
  }
  for (int i = 0; i < kArmJoints; ++i) EXPECT_TRUE(moved[i]) << "joint " << i << " never moved";
  EXPECT_EQ(TargetNoise(0, 1).apply(kMiddle), kMiddle) << "no noise at sigma 0";
}

// Stands for the expert: the same targets every step.
class Fixed : public Policy {
 public:
  void begin(const EpisodeSpec&, const Observation&) override { ++episodes; }
  Joints act(const Observation&) override { return kMiddle; }
  nlohmann::json report() const override { return {{"fixed", true}}; }
  int episodes = 0;
};

TEST(NoisyTargetsPolicy, EachEpisodesNoiseFollowsItsSeed) {
  Fixed expert;
  NoisyTargetsPolicy noisy(expert, 0.02);
  const auto first_targets = [&](uint64_t seed) {
    EpisodeSpec spec;
    spec.seed = seed;
    const Observation start{0, kMiddle, nullptr, nullptr};
    noisy.begin(spec, start);
    std::vector<Joints> out;
    for (int step = 0; step < 5; ++step) out.push_back(noisy.act(start));
    return out;
  };
  const std::vector<Joints> a = first_targets(11), again = first_targets(11),
                            other = first_targets(12);
  EXPECT_EQ(a, again) << "a new episode starts its noise afresh from the seed";
  EXPECT_NE(a, other);
  EXPECT_NE(a[0], kMiddle);
  EXPECT_EQ(expert.episodes, 3);
  EXPECT_EQ(noisy.report(), expert.report());
}

}  // namespace
}  // namespace slv::sim
