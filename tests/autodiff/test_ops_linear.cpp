// Gradient checks for ops_linear.cpp (matmul, linear), plus the frozen-weight
// and inference-mode behaviour of the tape shown on linear.
#include <gtest/gtest.h>

#include "autodiff/gradcheck.h"

namespace {

using gc::Refs;
using gc::Vars;
using slv::Tensor;
using slv::Var;
namespace ops = slv::ops;

TEST(LinearGrad, Matmul2DGradientsForBothOperands) {
  gc::Rng rng(41);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({3, 4})), gc::wrt(rng.uniform({4, 5}))},
      [](const Vars& v) { return ops::matmul(v[0], v[1]); },
      [](const Refs& r) { return ref::matmul(r[0], r[1]); }));
}

TEST(LinearGrad, Matmul3DFlattensLeadingDims) {
  gc::Rng rng(42);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 4})), gc::wrt(rng.uniform({4, 5}))},
      [](const Vars& v) { return ops::matmul(v[0], v[1]); },
      [](const Refs& r) { return ref::matmul(r[0], r[1]); }));
}

TEST(LinearGrad, LinearGradientsForInputWeightAndBias) {
  gc::Rng rng(43);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({5, 4})), gc::wrt(rng.uniform({3, 4})), gc::wrt(rng.uniform({3}))},
      [](const Vars& v) { return ops::linear(v[0], v[1], v[2]); },
      [](const Refs& r) { return ref::linear(r[0], r[1], &r[2]); }));
}

TEST(LinearGrad, LinearWithoutBiasGradientsForInputAndWeight) {
  gc::Rng rng(44);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({5, 4})), gc::wrt(rng.uniform({3, 4}))},
      [](const Vars& v) { return ops::linear(v[0], v[1], Var()); },
      [](const Refs& r) { return ref::linear(r[0], r[1], nullptr); }));
}

TEST(LinearGrad, LinearOn3DInputFlattensLeadingDims) {
  gc::Rng rng(45);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 4})), gc::wrt(rng.uniform({6, 4})), gc::wrt(rng.uniform({6}))},
      [](const Vars& v) { return ops::linear(v[0], v[1], v[2]); },
      [](const Refs& r) { return ref::linear(r[0], r[1], &r[2]); }));
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 4})), gc::wrt(rng.uniform({6, 4}))},
      [](const Vars& v) { return ops::linear(v[0], v[1], Var()); },
      [](const Refs& r) { return ref::linear(r[0], r[1], nullptr); }));
}

TEST(LinearGrad, EmbeddingGathersRowsAndSumsGradientsOfRepeatedIds) {
  gc::Rng rng(46);
  const std::vector<int> ids = {3, 0, 3, 5, 1, 3};  // id 3 three times, ids 2 and 4 unused
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({6, 4}))}, [&](const Vars& v) { return ops::embedding(v[0], ids); },
      [&](const Refs& r) { return ref::embedding(r[0], ids); }));
  EXPECT_THROW(ops::embedding(Var(Tensor({6, 4})), {6}), std::invalid_argument);
}

TEST(LinearGrad, OnlyTheTrainableOperandGetsAGradient) {
  gc::Rng rng(50);
  EXPECT_TRUE(gc::gradcheck(
      {gc::fixed(rng.uniform({2, 3, 4})), gc::wrt(rng.uniform({4, 5}))},
      [](const Vars& v) { return ops::matmul(v[0], v[1]); },
      [](const Refs& r) { return ref::matmul(r[0], r[1]); }));
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 4})), gc::fixed(rng.uniform({4, 5}))},
      [](const Vars& v) { return ops::matmul(v[0], v[1]); },
      [](const Refs& r) { return ref::matmul(r[0], r[1]); }));
  // Only the bias trainable (as when fine-tuning biases of a frozen layer).
  EXPECT_TRUE(gc::gradcheck(
      {gc::fixed(rng.uniform({5, 4})), gc::fixed(rng.uniform({3, 4})), gc::wrt(rng.uniform({3}))},
      [](const Vars& v) { return ops::linear(v[0], v[1], v[2]); },
      [](const Refs& r) { return ref::linear(r[0], r[1], &r[2]); }));
}

TEST(FrozenParameters, FrozenLinearWeightGetsNoGradientWhileInputDoes) {
  gc::Rng rng(46);
  slv::Parameter weight("w", rng.uniform({3, 4}));
  slv::Parameter bias("b", rng.uniform({3}));
  weight.set_frozen(true);
  Var x(rng.uniform({5, 4}), true);
  slv::Tape tape;
  Var loss;
  {
    slv::Recording on(tape);
    loss = ops::sum(ops::linear(x, weight.var(), bias.var()));
  }
  tape.backward(loss);
  EXPECT_FALSE(weight.var().has_grad()) << "a frozen weight must not even allocate a gradient";
  ASSERT_TRUE(x.has_grad());
  ASSERT_TRUE(bias.var().has_grad());
  // d sum(x W^T + b) / dx[r, i] = sum_o W[o, i]; / db[o] = rows.
  for (slv::Index r = 0; r < 5; ++r)
    for (slv::Index i = 0; i < 4; ++i) {
      float col = 0;
      for (slv::Index o = 0; o < 3; ++o) col += weight.value().data[o * 4 + i];
      EXPECT_NEAR(x.grad().data[r * 4 + i], col, 1e-5f);
    }
  for (slv::Index o = 0; o < 3; ++o) EXPECT_NEAR(bias.var().grad().data[o], 5.f, 1e-5f);
}

TEST(FrozenParameters, FrozenLinearWeightPassesTheGradCheck) {
  gc::Rng rng(47);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 4})), gc::fixed(rng.uniform({6, 4})),
       gc::fixed(rng.uniform({6}))},
      [](const Vars& v) { return ops::linear(v[0], v[1], v[2]); },
      [](const Refs& r) { return ref::linear(r[0], r[1], &r[2]); }));
}

TEST(FrozenParameters, WithoutRecordingNothingIsRecordedAndOutputsNeedNoGradient) {
  gc::Rng rng(48);
  Var x(rng.uniform({5, 4}), true);
  Var w(rng.uniform({3, 4}), true);
  slv::Tape tape;  // exists but is not recording
  Var y = ops::tanh(ops::linear(x, w, Var()));
  EXPECT_EQ(tape.size(), 0u);
  EXPECT_FALSE(y.requires_grad());
  EXPECT_EQ(slv::active_tape(), nullptr);
}

TEST(FrozenParameters, RecordingWithAllInputsFrozenRecordsNothing) {
  gc::Rng rng(49);
  Var x(rng.uniform({5, 4}), false);
  Var w(rng.uniform({3, 4}), false);
  slv::Tape tape;
  Var y;
  {
    slv::Recording on(tape);
    y = ops::tanh(ops::linear(x, w, Var()));
  }
  EXPECT_EQ(tape.size(), 0u);
  EXPECT_FALSE(y.requires_grad());
}

}  // namespace
