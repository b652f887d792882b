// Gradient checks for ops_loss.cpp: mse (plain and masked) and cross-entropy
// with padding rows.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "autodiff/gradcheck.h"

namespace {

using gc::Refs;
using gc::Vars;
using slv::Tensor;
using slv::Var;
namespace ops = slv::ops;

TEST(LossGrad, MseForPredictionAndTarget) {
  gc::Rng rng(111);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 4})), gc::wrt(rng.uniform({2, 3, 4}))},
      [](const Vars& v) { return ops::mse(v[0], v[1]); },
      [](const Refs& r) { return ref::mse(r[0], r[1]); }));
}

TEST(LossGrad, MseWithFixedTarget) {
  gc::Rng rng(112);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({5, 3})), gc::fixed(rng.uniform({5, 3}))},
      [](const Vars& v) { return ops::mse(v[0], v[1]); },
      [](const Refs& r) { return ref::mse(r[0], r[1]); }));
}

TEST(LossGrad, MaskedMseWeighsByTheMaskAndDividesByItsSum) {
  gc::Rng rng(113);
  // Zeros (masked out), ones and fractional weights.
  Tensor mask = rng.uniform({2, 3, 4}, 0.f, 2.f);
  for (slv::Index i = 0; i < mask.numel(); i += 3) mask.data[i] = 0.f;
  for (slv::Index i = 1; i < mask.numel(); i += 5) mask.data[i] = 1.f;
  const ref::RefTensor ref_mask = gc::to_ref(mask);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 4})), gc::wrt(rng.uniform({2, 3, 4}))},
      [&](const Vars& v) { return ops::mse(v[0], v[1], &mask); },
      [&](const Refs& r) { return ref::mse(r[0], r[1], &ref_mask); }));
}

TEST(LossGrad, MaskedOutElementsGetExactlyZeroGradient) {
  gc::Rng rng(114);
  Tensor mask = Tensor::full({4, 3}, 1.f);
  mask.data.head(3).setZero();  // the first row is masked
  Var pred(rng.uniform({4, 3}), true);
  Var target(rng.uniform({4, 3}));
  slv::Tape tape;
  Var loss;
  {
    slv::Recording on(tape);
    loss = ops::mse(pred, target, &mask);
  }
  tape.backward(loss);
  ASSERT_TRUE(pred.has_grad());
  for (int i = 0; i < 3; ++i) EXPECT_EQ(pred.grad().data[i], 0.f);
  EXPECT_FALSE(target.has_grad());
}

TEST(LossGrad, CrossEntropySkipsPaddingIds) {
  gc::Rng rng(115);
  // 6 rows, two of them padding (-1 and -100).
  const std::vector<int> targets = {2, -1, 0, 4, -100, 1};
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 5}, -2.f, 2.f))},
      [&](const Vars& v) { return ops::cross_entropy(v[0], targets); },
      [&](const Refs& r) { return ref::cross_entropy(r[0], targets); }));
}

TEST(LossGrad, CrossEntropyGradientOn2DLogitsWithoutPadding) {
  gc::Rng rng(116);
  const std::vector<int> targets = {0, 3, 3, 1};
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({4, 4}, -2.f, 2.f))},
      [&](const Vars& v) { return ops::cross_entropy(v[0], targets); },
      [&](const Refs& r) { return ref::cross_entropy(r[0], targets); }));
}

TEST(LossGrad, CrossEntropyPaddingRowsGetExactlyZeroGradient) {
  gc::Rng rng(117);
  Var logits(rng.uniform({3, 4}), true);
  slv::Tape tape;
  Var loss;
  {
    slv::Recording on(tape);
    loss = ops::cross_entropy(logits, {1, -1, 2});
  }
  tape.backward(loss);
  ASSERT_TRUE(logits.has_grad());
  for (int j = 0; j < 4; ++j) EXPECT_EQ(logits.grad().data[4 + j], 0.f);
}

// A row whose loss is above the cap counts as the cap and gets no gradient; the
// others keep their loss and gradient, still divided by every counted row.
TEST(LossGrad, CrossEntropyCapsEachRowsLoss) {
  Tensor x({3, 4});
  x.data << 0, 0, 0, 0,  //
      8, 0, 0, 0,        // target 1 costs about 8 nats, above the cap
      1, 2, 3, 4;
  const std::vector<int> targets = {2, 1, 3};
  const float cap = 3;
  const auto loss_and_grad = [&](float with_cap, Tensor& grad) {
    Var logits(x, true);
    slv::Tape tape;
    Var loss;
    {
      slv::Recording on(tape);
      loss = ops::cross_entropy(logits, targets, with_cap);
    }
    tape.backward(loss);
    grad = logits.grad();
    return loss.value().data[0];
  };
  Tensor capped, plain;
  const float a = loss_and_grad(cap, capped);
  const float b = loss_and_grad(std::numeric_limits<float>::infinity(), plain);
  const float row0 = std::log(4.f),
              row2 = std::log(1 + std::exp(-1.f) + std::exp(-2.f) + std::exp(-3.f));
  EXPECT_NEAR(a, (row0 + cap + row2) / 3, 1e-5);
  EXPECT_GT(b, a + 1);
  for (int j = 0; j < 4; ++j) {
    EXPECT_EQ(capped.data[4 + j], 0.f) << j;
    EXPECT_NE(plain.data[4 + j], 0.f) << j;
    EXPECT_FLOAT_EQ(capped.data[j], plain.data[j]) << j;
    EXPECT_FLOAT_EQ(capped.data[8 + j], plain.data[8 + j]) << j;
  }
}

TEST(LossGrad, CrossEntropyBelowTheCapIsUnchanged) {
  gc::Rng rng(118);
  const std::vector<int> targets = {2, -1, 0, 4, 1, 3};
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 5}, -1.f, 1.f))},
      [&](const Vars& v) { return ops::cross_entropy(v[0], targets, 10.f); },
      [&](const Refs& r) { return ref::cross_entropy(r[0], targets); }));
}

}  // namespace
