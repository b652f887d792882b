// Clipping by the global norm: the gradients are scaled as one vector, a shorter one and a bound
// of 0 leave them alone, frozen and gradless parameters are not counted, and the norm returned is
// the one before scaling.
#include <gtest/gtest.h>

#include <stdexcept>

#include "optim/gradient_clip.h"

namespace slv {
namespace {

// Two parameters whose gradients (3, 4) and (12) make one vector of norm 13.
struct TwoGradients {
  Parameter a{"a", Tensor({2})}, b{"b", Tensor({1})};
  TwoGradients() {
    a.var().grad().data << 3.0f, 4.0f;
    b.var().grad().data << 12.0f;
  }
  std::vector<Parameter*> both() { return {&a, &b}; }
};

TEST(ClipGradientNorm, ScalesAllGradientsAsOneVectorDownToTheBound) {
  TwoGradients g;
  EXPECT_DOUBLE_EQ(clip_gradient_norm(g.both(), 6.5), 13.0);
  EXPECT_FLOAT_EQ(g.a.var().grad().data[0], 1.5f);
  EXPECT_FLOAT_EQ(g.a.var().grad().data[1], 2.0f);
  EXPECT_FLOAT_EQ(g.b.var().grad().data[0], 6.0f);
}

TEST(ClipGradientNorm, LeavesAShorterGradientAloneAndOnlyMeasuresWithABoundOfZero) {
  for (double bound : {13.0, 20.0, 0.0}) {
    TwoGradients g;
    EXPECT_DOUBLE_EQ(clip_gradient_norm(g.both(), bound), 13.0) << bound;
    EXPECT_EQ(g.a.var().grad().data[1], 4.0f) << bound;
    EXPECT_EQ(g.b.var().grad().data[0], 12.0f) << bound;
  }
}

TEST(ClipGradientNorm, LeavesOutFrozenParametersAndThoseWithoutAGradient) {
  TwoGradients g;
  g.b.set_frozen(true);
  Parameter none("none", Tensor::full({3}, 1.0f));
  EXPECT_DOUBLE_EQ(clip_gradient_norm({&g.a, &g.b, &none}, 2.5), 5.0);
  EXPECT_FLOAT_EQ(g.a.var().grad().data[0], 1.5f);
  EXPECT_FALSE(none.var().has_grad());  // not given a zero gradient by being measured
}

TEST(ClipGradientNorm, RefusesANegativeBound) {
  TwoGradients g;
  EXPECT_THROW(clip_gradient_norm(g.both(), -1.0), std::invalid_argument);
  EXPECT_EQ(g.b.var().grad().data[0], 12.0f);
}

}  // namespace
}  // namespace slv
