// Gradient checks for ops_shape.cpp: reshape, concat, slice.
#include <gtest/gtest.h>

#include "autodiff/gradcheck.h"

namespace {

using gc::Refs;
using gc::Vars;
namespace ops = slv::ops;

TEST(ShapeGrad, ReshapeInfersMinusOneAndPassesTheGradientThrough) {
  gc::Rng rng(31);
  // A nonlinearity after the reshape makes the check sensitive to element order.
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 4})), gc::fixed(rng.uniform({6, 4}))},
      [](const Vars& v) {
        return ops::mul(ops::reshape(v[0], {-1, 4}), v[1]);
      },
      [](const Refs& r) {
        return ref::mul(ref::reshape(r[0], {-1, 4}), r[1]);
      }));
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 4}))},
      [](const Vars& v) {
        return ops::reshape(v[0], {4, -1});
      },
      [](const Refs& r) {
        return ref::reshape(r[0], {4, -1});
      }));
}

TEST(ShapeGrad, ConcatRoutesEachPartsGradientBackAlongEveryAxis) {
  gc::Rng rng(32);
  struct Case {
    int axis;
    slv::Shape a, b, c;
  };
  const Case cases[] = {
      {0, {1, 3, 4}, {2, 3, 4}, {3, 3, 4}},
      {1, {2, 1, 4}, {2, 3, 4}, {2, 2, 4}},
      {2, {2, 3, 1}, {2, 3, 4}, {2, 3, 2}},
      {-1, {2, 3, 2}, {2, 3, 1}, {2, 3, 3}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.axis);
    EXPECT_TRUE(gc::gradcheck(
        {gc::wrt(rng.uniform(c.a)), gc::fixed(rng.uniform(c.b)), gc::wrt(rng.uniform(c.c))},
        [&](const Vars& v) {
          return ops::concat({v[0], v[1], v[2]}, c.axis);
        },
        [&](const Refs& r) {
          return ref::concat({r[0], r[1], r[2]}, c.axis);
        }));
  }
}

TEST(ShapeGrad, SliceScattersTheGradientIntoItsWindowOnly) {
  gc::Rng rng(33);
  struct Case {
    int axis;
    slv::Index start, length;
  };
  const Case cases[] = {{0, 1, 2}, {1, 0, 2}, {1, 2, 1}, {2, 1, 3}, {-1, 3, 2}};
  for (const Case& c : cases) {
    SCOPED_TRACE(testing::Message() << "axis " << c.axis << " start " << c.start);
    EXPECT_TRUE(gc::gradcheck(
        {gc::wrt(rng.uniform({3, 4, 5}))},
        [&](const Vars& v) { return ops::slice(v[0], c.axis, c.start, c.length); },
        [&](const Refs& r) { return ref::slice(r[0], c.axis, c.start, c.length); }));
  }
}

TEST(ShapeGrad, SlicesOfOneTensorAccumulateTheirGradients) {
  gc::Rng rng(34);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 6}))},
      [](const Vars& v) { return ops::mul(ops::slice(v[0], 1, 0, 4), ops::slice(v[0], 1, 2, 4)); },
      [](const Refs& r) {
        return ref::mul(ref::slice(r[0], 1, 0, 4), ref::slice(r[0], 1, 2, 4));
      }));
}

}  // namespace
