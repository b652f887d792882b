// Gradient checks for ops_spatial.cpp: SARNN's spatial softmax (keypoints in
// [0, 1], x from the column, y from the row) and its inverse, the heatmap.
#include <gtest/gtest.h>

#include "autodiff/gradcheck.h"

namespace {

using gc::Refs;
using gc::Vars;
namespace ops = slv::ops;

TEST(SpatialGrad, SpatialSoftmaxGradientAtTemperatureOne) {
  gc::Rng rng(71);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 5, 7}, -2.f, 2.f))},
      [](const Vars& v) { return ops::spatial_softmax(v[0], 1.f); },
      [](const Refs& r) { return ref::spatial_softmax(r[0], 1.0); }));
}

TEST(SpatialGrad, SpatialSoftmaxGradientAtTemperature0p05) {
  // x / 0.05 spans +-20: a peaked but not one-hot softmax, so the gradient is
  // still well above float32 noise.
  gc::Rng rng(72);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 6, 4}, -1.f, 1.f))},
      [](const Vars& v) { return ops::spatial_softmax(v[0], 0.05f); },
      [](const Refs& r) { return ref::spatial_softmax(r[0], 0.05); }));
}

TEST(SpatialGrad, SpatialSoftmaxPointsAreColumnThenRowInUnitSquare) {
  // A single hot pixel at row 1, column 4 of a 3x6 map: point = (4/5, 1/2).
  slv::Tensor x = slv::Tensor::full({1, 1, 3, 6}, -50.f);
  x.data[1 * 6 + 4] = 50.f;
  const slv::Tensor p = ops::spatial_softmax(slv::Var(x), 1.f).value();
  ASSERT_EQ(p.shape, (slv::Shape{1, 1, 2}));
  EXPECT_NEAR(p.data[0], 0.8f, 1e-5f);
  EXPECT_NEAR(p.data[1], 0.5f, 1e-5f);
}

TEST(SpatialGrad, GaussianHeatmapGradientForThePoints) {
  gc::Rng rng(73);
  for (float size : {0.1f, 0.05f}) {
    SCOPED_TRACE(size);
    EXPECT_TRUE(gc::gradcheck(
        {gc::wrt(rng.uniform({2, 3, 2}, 0.f, 1.f))},
        [&](const Vars& v) { return ops::gaussian_heatmap(v[0], 5, 7, size); },
        [&](const Refs& r) { return ref::gaussian_heatmap(r[0], 5, 7, size); }));
  }
}

TEST(SpatialGrad, GaussianHeatmapPeaksAtThePoint) {
  // Point (x, y) = (0.25, 1) on a 3-row, 5-column map peaks at row 2, column 1.
  const slv::Tensor p = slv::Tensor::of({1, 1, 2}, {0.25f, 1.f});
  const slv::Tensor h = ops::gaussian_heatmap(slv::Var(p), 3, 5, 0.1f).value();
  ASSERT_EQ(h.shape, (slv::Shape{1, 1, 3, 5}));
  EXPECT_NEAR(h.data[2 * 5 + 1], 1.f, 1e-6f);
  EXPECT_LT(h.data[1 * 5 + 2], 1.f);
}

TEST(SpatialGrad, SpatialSoftmaxIntoHeatmapChainGradient) {
  gc::Rng rng(74);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 2, 4, 5}, -2.f, 2.f))},
      [](const Vars& v) {
        return ops::gaussian_heatmap(ops::spatial_softmax(v[0], 0.5f), 4, 5, 0.1f);
      },
      [](const Refs& r) {
        return ref::gaussian_heatmap(ref::spatial_softmax(r[0], 0.5), 4, 5, 0.1);
      }));
}

}  // namespace
