// Gradient checks for ops_norm.cpp: softmax, log_softmax, layer_norm.
#include <gtest/gtest.h>

#include "autodiff/gradcheck.h"

namespace {

using gc::Refs;
using gc::Vars;
namespace ops = slv::ops;

TEST(NormGrad, SoftmaxGradientOverTheLastAxis) {
  gc::Rng rng(51);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 5}, -3.f, 3.f))},
      [](const Vars& v) { return ops::softmax(v[0]); },
      [](const Refs& r) { return ref::softmax(r[0]); }));
}

TEST(NormGrad, LogSoftmaxGradientOverTheLastAxis) {
  gc::Rng rng(52);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 3, 5}, -3.f, 3.f))},
      [](const Vars& v) { return ops::log_softmax(v[0]); },
      [](const Refs& r) { return ref::log_softmax(r[0]); }));
}

TEST(NormGrad, SoftmaxIsStableForLargeLogits) {
  // Logits around 100 overflow a naive exp in float32; the values are shifted
  // by a per-row offset so that only the max-subtracted form stays finite.
  gc::Rng rng(53);
  slv::Tensor x = rng.uniform({4, 6}, -2.f, 2.f);
  for (slv::Index r = 0; r < 4; ++r) x.data.segment(r * 6, 6) += 100.f * static_cast<float>(r);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(x)}, [](const Vars& v) { return ops::softmax(v[0]); },
      [](const Refs& r) { return ref::softmax(r[0]); }));
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(x)}, [](const Vars& v) { return ops::log_softmax(v[0]); },
      [](const Refs& r) { return ref::log_softmax(r[0]); }));
}

TEST(NormGrad, LayerNormGradientsForInputGammaAndBeta) {
  gc::Rng rng(54);
  for (slv::Shape shape : {slv::Shape{4, 6}, slv::Shape{2, 3, 8}}) {
    const slv::Index d = shape.back();
    EXPECT_TRUE(gc::gradcheck(
        {gc::wrt(rng.uniform(shape, -2.f, 2.f)), gc::wrt(rng.uniform({d}, 0.5f, 1.5f)),
         gc::wrt(rng.uniform({d}))},
        [](const Vars& v) { return ops::layer_norm(v[0], v[1], v[2]); },
        [](const Refs& r) { return ref::layer_norm(r[0], r[1], r[2]); }));
  }
}

TEST(NormGrad, LayerNormHonoursEps) {
  // A row with tiny variance: eps dominates the denominator, so a kernel that
  // ignores eps (or applies it outside the sqrt) fails the forward check.
  gc::Rng rng(55);
  slv::Tensor x = rng.uniform({3, 5}, -1e-2f, 1e-2f);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(x), gc::fixed(rng.uniform({5}, 0.5f, 1.5f)), gc::fixed(rng.uniform({5}))},
      [](const Vars& v) { return ops::layer_norm(v[0], v[1], v[2], 1e-3f); },
      [](const Refs& r) { return ref::layer_norm(r[0], r[1], r[2], 1e-3); }));
}

}  // namespace
