// Gradient checks for ops_conv.cpp: conv2d and conv_transpose2d over several
// channel counts and kernel sizes, batch >= 2 and non-square maps, so that a
// swapped H/W, Cin/Cout or kernel flip shows up.
#include <gtest/gtest.h>

#include "autodiff/gradcheck.h"

namespace {

using gc::Refs;
using gc::Vars;
using slv::Var;
namespace ops = slv::ops;

struct ConvCase {
  slv::Index batch, cin, cout, height, width, k;
};
const ConvCase kConvCases[] = {
    {2, 1, 1, 4, 5, 1},  // 1x1 kernel
    {2, 1, 3, 5, 4, 2},
    {2, 3, 2, 5, 7, 3},
    {3, 2, 4, 6, 5, 3},
    {2, 2, 2, 7, 6, 4},
    // Rows at least one vector wide (simd.h: 16 floats with AVX-512, 8 with
    // AVX2) take the direct kernel (conv_direct.h) wherever a valid convolution
    // is computed: 11 channels = blocks of 5 and 6, an odd row count leaves a
    // single row, 18, 19 or 21 columns end with an overlapping column block at
    // either width, and fewer output than input channels (the last case) make
    // conv2d's input gradient a full convolution over a padded copy. Both weight
    // gradients take the direct kernel too, in blocks of output channels by one
    // kernel row, for each kernel size from 1 to 5, with and without a last,
    // partial vector of columns at each vector width.
    {2, 2, 11, 5, 21, 3},
    {2, 3, 9, 4, 22, 2},
    {2, 5, 2, 4, 20, 3},
    {2, 4, 3, 3, 17, 1},
    {2, 2, 7, 4, 20, 4},
    {2, 2, 3, 7, 20, 5},
    {2, 2, 3, 6, 21, 5},
};

std::string describe(const ConvCase& c) {
  return testing::PrintToString(
      std::vector<slv::Index>{c.batch, c.cin, c.cout, c.height, c.width, c.k});
}

TEST(ConvGrad, Conv2dGradientsForInputWeightAndBiasAcrossShapes) {
  gc::Rng rng(61);
  for (const ConvCase& c : kConvCases) {
    SCOPED_TRACE(describe(c));
    EXPECT_TRUE(gc::gradcheck(
        {gc::wrt(rng.uniform({c.batch, c.cin, c.height, c.width})),
         gc::wrt(rng.uniform({c.cout, c.cin, c.k, c.k})), gc::wrt(rng.uniform({c.cout}))},
        [](const Vars& v) { return ops::conv2d(v[0], v[1], v[2]); },
        [](const Refs& r) { return ref::conv2d(r[0], r[1], &r[2]); }));
  }
}

TEST(ConvGrad, Conv2dWithoutBiasGradientsForInputAndWeight) {
  gc::Rng rng(62);
  const ConvCase c{2, 3, 2, 5, 6, 3};
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({c.batch, c.cin, c.height, c.width})),
       gc::wrt(rng.uniform({c.cout, c.cin, c.k, c.k}))},
      [](const Vars& v) { return ops::conv2d(v[0], v[1], Var()); },
      [](const Refs& r) { return ref::conv2d(r[0], r[1], nullptr); }));
}

TEST(ConvGrad, Conv2dFrozenWeightGetsNoGradient) {
  gc::Rng rng(63);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 2, 5, 6})), gc::fixed(rng.uniform({3, 2, 3, 3})),
       gc::fixed(rng.uniform({3}))},
      [](const Vars& v) { return ops::conv2d(v[0], v[1], v[2]); },
      [](const Refs& r) { return ref::conv2d(r[0], r[1], &r[2]); }));
}

TEST(ConvGrad, ConvTranspose2dGradientsForInputWeightAndBiasAcrossShapes) {
  gc::Rng rng(64);
  for (const ConvCase& c : kConvCases) {
    SCOPED_TRACE(describe(c));
    EXPECT_TRUE(gc::gradcheck(
        {gc::wrt(rng.uniform({c.batch, c.cin, c.height, c.width})),
         gc::wrt(rng.uniform({c.cin, c.cout, c.k, c.k})), gc::wrt(rng.uniform({c.cout}))},
        [](const Vars& v) { return ops::conv_transpose2d(v[0], v[1], v[2]); },
        [](const Refs& r) { return ref::conv_transpose2d(r[0], r[1], &r[2]); }));
  }
}

TEST(ConvGrad, ConvTranspose2dWithoutBiasGradientsForInputAndWeight) {
  gc::Rng rng(65);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 4, 5})), gc::wrt(rng.uniform({3, 2, 3, 3}))},
      [](const Vars& v) { return ops::conv_transpose2d(v[0], v[1], Var()); },
      [](const Refs& r) { return ref::conv_transpose2d(r[0], r[1], nullptr); }));
}

TEST(ConvGrad, ConvTransposeIsTheAdjointOfConv) {
  // <conv2d(x, W), y> == <x, conv_transpose2d(y, W)> with W read in the
  // [Cout, Cin, k, k] layout by conv2d and as [Cin', Cout'] = [Cout, Cin] by
  // the transpose: checks the two layouts against each other, not only each
  // against its own reference.
  gc::Rng rng(66);
  const slv::Tensor x = rng.uniform({2, 3, 6, 5}), w = rng.uniform({4, 3, 3, 3});
  const slv::Tensor y = rng.uniform({2, 4, 4, 3});
  const slv::Tensor cx = ops::conv2d(Var(x), Var(w), Var()).value();
  const slv::Tensor ty = ops::conv_transpose2d(Var(y), Var(w), Var()).value();
  ASSERT_EQ(cx.shape, y.shape);
  ASSERT_EQ(ty.shape, x.shape);
  const double lhs = (cx.data.cast<double>() * y.data.cast<double>()).sum();
  const double rhs = (x.data.cast<double>() * ty.data.cast<double>()).sum();
  EXPECT_NEAR(lhs, rhs, 1e-4 * std::max(1.0, std::abs(lhs)));
}

}  // namespace
