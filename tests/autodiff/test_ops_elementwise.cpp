// Gradient checks for ops_elementwise.cpp: broadcasting binaries, unaries and
// reductions.
#include <gtest/gtest.h>

#include "autodiff/gradcheck.h"

namespace {

using gc::Refs;
using gc::Vars;
namespace ops = slv::ops;

// The broadcasting cases every binary op must handle. Both operands require a
// gradient, so the reduction of the broadcast operand's gradient is checked.
struct BroadcastCase {
  const char* name;
  slv::Shape a, b;
};
const BroadcastCase kBroadcastCases[] = {
    {"equal", {2, 3, 4}, {2, 3, 4}},
    {"suffix [B,T,C]+[C]", {2, 3, 4}, {4}},
    {"suffix on the left [C]+[B,T,C]", {4}, {2, 3, 4}},
    {"size-1 dims [B,1,C]*[1,T,1]", {2, 1, 4}, {1, 3, 1}},
    {"size-1 and missing dims [T,1]*[B,1,C]", {3, 1}, {2, 1, 4}},
    {"two-dim suffix [T,C]+[B,T,C]", {3, 4}, {2, 3, 4}},
    {"size-1 suffix [B,T,C]+[1,C]", {2, 3, 4}, {1, 4}},
    {"rank-0 scalar", {}, {2, 3}},
};

template <typename Op, typename RefOp>
void check_binary(Op op, RefOp ref_op, unsigned seed) {
  gc::Rng rng(seed);
  for (const BroadcastCase& c : kBroadcastCases) {
    SCOPED_TRACE(c.name);
    EXPECT_TRUE(gc::gradcheck(
        {gc::wrt(rng.uniform(c.a)), gc::wrt(rng.uniform(c.b))},
        [&](const Vars& v) { return op(v[0], v[1]); },
        [&](const Refs& r) { return ref_op(r[0], r[1]); }));
  }
}

TEST(ElementwiseGrad, AddBroadcastsAndReducesGradients) {
  check_binary(ops::add, ref::add, 11);
}

TEST(ElementwiseGrad, SubBroadcastsAndNegatesTheSecondGradient) {
  check_binary(ops::sub, ref::sub, 12);
}

TEST(ElementwiseGrad, MulBroadcastsAndReducesGradients) {
  check_binary(ops::mul, ref::mul, 13);
}

TEST(ElementwiseGrad, MulWithAFrozenOperandLeavesItWithoutGradient) {
  gc::Rng rng(14);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 4})), gc::fixed(rng.uniform({4}))},
      [](const Vars& v) { return ops::mul(v[0], v[1]); },
      [](const Refs& r) { return ref::mul(r[0], r[1]); }));
}

TEST(ElementwiseGrad, SameVarAsBothOperandsAccumulatesBothGradients) {
  gc::Rng rng(141);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({3, 4}))}, [](const Vars& v) { return ops::mul(v[0], v[0]); },
      [](const Refs& r) { return ref::mul(r[0], r[0]); }));
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({3, 4}))}, [](const Vars& v) { return ops::add(v[0], v[0]); },
      [](const Refs& r) { return ref::add(r[0], r[0]); }));
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({3, 4}))}, [](const Vars& v) { return ops::sub(v[0], v[0]); },
      [](const Refs& r) { return ref::sub(r[0], r[0]); }));
}

TEST(ElementwiseGrad, ScaleMultipliesTheGradientByTheFactor) {
  gc::Rng rng(15);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({3, 5}))}, [](const Vars& v) { return ops::scale(v[0], -2.5f); },
      [](const Refs& r) { return ref::scale(r[0], -2.5); }));
}

// Unary ops are smooth except relu-like kinks at 0; inputs keep |x| >= 0.1.
TEST(ElementwiseGrad, ReluPassesTheGradientOnlyForPositiveInputs) {
  gc::Rng rng(16);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.away_from_zero({4, 6}, 0.1f, 2.f))},
      [](const Vars& v) { return ops::relu(v[0]); },
      [](const Refs& r) { return ref::relu(r[0]); }));
}

TEST(ElementwiseGrad, LeakyReluScalesNegativeInputGradientsBySlope) {
  gc::Rng rng(17);
  for (float slope : {0.01f, 0.2f}) {
    SCOPED_TRACE(slope);
    EXPECT_TRUE(gc::gradcheck(
        {gc::wrt(rng.away_from_zero({4, 6}, 0.1f, 2.f))},
        [&](const Vars& v) { return ops::leaky_relu(v[0], slope); },
        [&](const Refs& r) { return ref::leaky_relu(r[0], slope); }));
  }
}

TEST(ElementwiseGrad, SquaredReluGradientIsTwiceThePositivePart) {
  gc::Rng rng(18);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.away_from_zero({4, 6}, 0.1f, 2.f))},
      [](const Vars& v) { return ops::squared_relu(v[0]); },
      [](const Refs& r) { return ref::squared_relu(r[0]); }));
}

TEST(ElementwiseGrad, SigmoidGradientIsYTimesOneMinusY) {
  gc::Rng rng(19);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({4, 6}, -4.f, 4.f))}, [](const Vars& v) { return ops::sigmoid(v[0]); },
      [](const Refs& r) { return ref::sigmoid(r[0]); }));
}

TEST(ElementwiseGrad, TanhGradientIsOneMinusYSquared) {
  gc::Rng rng(20);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({4, 6}, -3.f, 3.f))}, [](const Vars& v) { return ops::tanh(v[0]); },
      [](const Refs& r) { return ref::tanh(r[0]); }));
}

TEST(ElementwiseGrad, ExpGradientIsItsOutput) {
  gc::Rng rng(21);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({4, 6}, -3.f, 3.f))}, [](const Vars& v) { return ops::exp(v[0]); },
      [](const Refs& r) { return ref::exp(r[0]); }));
}

TEST(ReductionGrad, SumGivesOneValueAndBroadcastsTheSeed) {
  gc::Rng rng(22);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 4}))}, [](const Vars& v) { return ops::sum(v[0]); },
      [](const Refs& r) { return ref::sum(r[0]); }));
}

TEST(ReductionGrad, MeanDividesByTheElementCount) {
  gc::Rng rng(23);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 4}))}, [](const Vars& v) { return ops::mean(v[0]); },
      [](const Refs& r) { return ref::mean(r[0]); }));
}

TEST(ReductionGrad, MeanOfAProductChainsThroughBothOperands) {
  gc::Rng rng(24);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({3, 4})), gc::wrt(rng.uniform({3, 4}))},
      [](const Vars& v) { return ops::mean(ops::mul(ops::tanh(v[0]), v[1])); },
      [](const Refs& r) { return ref::mean(ref::mul(ref::tanh(r[0]), r[1])); }));
}

}  // namespace
