#include <gtest/gtest.h>

#include "policy.h"

namespace slv::sim {
namespace {

Joints with_gripper(double opening) {
  Joints j{0.1, -0.2, 0.3, -2.0, 0.0, 1.6, 0.8, 0.0};
  j[kArmJoints] = opening;
  return j;
}

TEST(GripperLoop, ClosesFullyBelow26MmAndOpensFullyAbove34MmHoldingBetween) {
  GripperLoop loop;
  const auto command = [&](double predicted) {
    return loop.targets(with_gripper(predicted))[kArmJoints];
  };
  EXPECT_DOUBLE_EQ(command(0.040), kGripperOpen);
  EXPECT_DOUBLE_EQ(command(0.030), kGripperOpen);  // between the two: stays open
  EXPECT_DOUBLE_EQ(command(0.025), 0.0);           // closes, and squeezes fully
  EXPECT_DOUBLE_EQ(command(0.020), 0.0);
  EXPECT_DOUBLE_EQ(command(0.030), 0.0);  // a prediction drifting up does not open the hand
  EXPECT_DOUBLE_EQ(command(0.033), 0.0);
  EXPECT_DOUBLE_EQ(command(0.035), kGripperOpen);  // opens
  EXPECT_DOUBLE_EQ(command(0.030), kGripperOpen);
  EXPECT_DOUBLE_EQ(command(0.001), 0.0);
  loop.reset();  // a new episode starts open whatever the last one ended with
  EXPECT_DOUBLE_EQ(command(0.030), kGripperOpen);
}

TEST(GripperLoop, TheArmGoesAsPredictedAndTheModelSeesItsOwnLastOpening) {
  GripperLoop loop;
  const Joints measured = with_gripper(0.0185);     // a hand closed on a cube
  EXPECT_EQ(loop.model_input(measured), measured);  // before any prediction: as measured
  const Joints predicted = with_gripper(0.027);
  const Joints sent = loop.targets(predicted);
  for (int j = 0; j < kArmJoints; ++j) EXPECT_EQ(sent[size_t(j)], predicted[size_t(j)]);
  Joints expected = measured;
  expected[kArmJoints] = 0.027;
  EXPECT_EQ(loop.model_input(measured), expected);
  loop.reset();
  EXPECT_EQ(loop.model_input(measured), measured);
}

}  // namespace
}  // namespace slv::sim
