// The tape itself: when ops record, how gradients accumulate, what frozen means, how many threads
// the ops see.
#include <gtest/gtest.h>
#include <omp.h>

#include "autodiff/ops.h"

namespace slv {
namespace {

TEST(Tape, OpsOutsideARecordingRecordNothingAndNeedNoGradient) {
  Tape tape;
  Var x(Tensor::of({2}, {1.0f, -2.0f}), true);
  Var y = ops::tanh(x);
  EXPECT_EQ(tape.size(), 0u);
  EXPECT_FALSE(y.requires_grad());
}

TEST(Tape, OpsOnConstantsRecordNothingEvenWhileRecording) {
  Tape tape;
  Recording on(tape);
  Var x(Tensor::of({2}, {1.0f, -2.0f}), false);
  Var y = ops::sigmoid(x);
  EXPECT_EQ(tape.size(), 0u);
  EXPECT_FALSE(y.requires_grad());
}

TEST(Tape, BackwardOfASumOfProductsGivesTheOtherFactor) {
  Tape tape;
  Var a(Tensor::of({3}, {1.0f, 2.0f, 3.0f}), true);
  Var b(Tensor::of({3}, {4.0f, 5.0f, 6.0f}), true);
  Var loss;
  {
    Recording on(tape);
    loss = ops::sum(ops::mul(a, b));
  }
  EXPECT_EQ(tape.size(), 2u);
  tape.backward(loss);
  EXPECT_EQ(tape.size(), 0u);  // backward clears the tape
  EXPECT_FLOAT_EQ(loss.value().data[0], 32.0f);
  EXPECT_TRUE(a.grad().data.isApprox(b.value().data));
  EXPECT_TRUE(b.grad().data.isApprox(a.value().data));
}

TEST(Tape, GradientsAccumulateUntilZeroed) {
  Var x(Tensor::of({1}, {3.0f}), true);
  for (int i = 0; i < 2; ++i) {
    Tape tape;
    Var loss;
    {
      Recording on(tape);
      loss = ops::sum(ops::scale(x, 2.0f));
    }
    tape.backward(loss);
  }
  EXPECT_FLOAT_EQ(x.grad().data[0], 4.0f);
  x.zero_grad();
  EXPECT_FALSE(x.has_grad());
}

TEST(Tape, AVariableUsedTwiceCollectsBothPaths) {
  Tape tape;
  Var x(Tensor::of({1}, {3.0f}), true);
  Var loss;
  {
    Recording on(tape);
    loss = ops::sum(ops::mul(x, x));  // d(x^2)/dx = 2x
  }
  tape.backward(loss);
  EXPECT_FLOAT_EQ(x.grad().data[0], 6.0f);
}

TEST(Tape, FrozenParameterGetsNoGradientWhileItsInputDoes) {
  Parameter weight("w", Tensor::of({2, 2}, {1.0f, 2.0f, 3.0f, 4.0f}));
  weight.set_frozen(true);
  Var x(Tensor::of({1, 2}, {1.0f, 1.0f}), true);
  Tape tape;
  Var loss;
  {
    Recording on(tape);
    loss = ops::sum(ops::linear(x, weight.var(), Var()));
  }
  tape.backward(loss);
  EXPECT_FALSE(weight.var().has_grad());
  // d/dx sum(x W^T) = column sums of W.
  EXPECT_FLOAT_EQ(x.grad().data[0], 4.0f);
  EXPECT_FLOAT_EQ(x.grad().data[1], 6.0f);
}

TEST(Tape, RecordingsNestAndRestoreTheOuterTape) {
  Tape outer, inner;
  Var x(Tensor::of({1}, {1.0f}), true);
  {
    Recording a(outer);
    {
      Recording b(inner);
      ops::exp(x);
      EXPECT_EQ(active_tape(), &inner);
    }
    EXPECT_EQ(active_tape(), &outer);
    ops::exp(x);
  }
  EXPECT_EQ(active_tape(), nullptr);
  EXPECT_EQ(inner.size(), 1u);
  EXPECT_EQ(outer.size(), 1u);
}

TEST(Tape, BackwardRejectsANonScalarLossAndAMisshapenSeed) {
  Tape tape;
  Var x(Tensor::of({2}, {1.0f, 2.0f}), true);
  Var y;
  {
    Recording on(tape);
    y = ops::exp(x);
  }
  EXPECT_THROW(tape.backward(y), std::invalid_argument);
  EXPECT_THROW(tape.backward(y, Tensor::zeros({3})), std::invalid_argument);
}

// The first gradient is written into a new buffer, later ones are added to it, and after
// zero_grad the next is written again; x.grad() of a value that has none reads zeros.
TEST(Tape, AccumulateGradWritesTheFirstGradientAndAddsTheRest) {
  Var x(Tensor::of({3}, {1.0f, 2.0f, 3.0f}), true);
  EXPECT_FALSE(x.has_grad());
  const Eigen::ArrayXf g = Eigen::ArrayXf::Constant(3, 0.5f);
  x.accumulate_grad(g * 2.0f);
  ASSERT_TRUE(x.has_grad());
  EXPECT_EQ(x.grad().shape, (Shape{3}));
  EXPECT_TRUE((x.grad().data == 1.0f).all());
  x.accumulate_grad(g);
  EXPECT_TRUE((x.grad().data == 1.5f).all());
  x.zero_grad();
  x.accumulate_grad(-g);
  EXPECT_TRUE((x.grad().data == -0.5f).all());
  Var y(Tensor::of({2}, {1.0f, 1.0f}), true);
  EXPECT_TRUE((y.grad().data == 0.0f).all());
}

// Inside a parallel region (a batch's parts running at once) each op keeps to its own thread.
TEST(Tape, OpsSeeOneThreadInsideAParallelRegion) {
  if (omp_get_thread_limit() < 2) GTEST_SKIP() << "OpenMP allows one thread only";
  const int before = num_threads();
  set_num_threads(2);
  int inside[2] = {0, 0};
#pragma omp parallel num_threads(2)
  inside[omp_get_thread_num()] = omp_in_parallel() ? num_threads() : -1;
  set_num_threads(before);
  EXPECT_EQ(inside[0], 1);
  EXPECT_EQ(inside[1], 1);
}

TEST(Tape, ThreadCountIsConfigurable) {
  const int before = num_threads();
  set_num_threads(1);
  EXPECT_EQ(num_threads(), 1);
  set_num_threads(before);
  EXPECT_THROW(set_num_threads(0), std::invalid_argument);
}

}  // namespace
}  // namespace slv
