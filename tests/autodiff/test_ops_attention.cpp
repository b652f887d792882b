// Gradient checks for ops_attention.cpp: multi-head self-attention with one
// and four heads, and the probabilities it reports.
#include <gtest/gtest.h>

#include "autodiff/gradcheck.h"
#include "autodiff/layers.h"

namespace {

using gc::Refs;
using gc::Vars;
namespace ops = slv::ops;

constexpr slv::Index kBatch = 2, kTime = 4, kDim = 8;

void check_heads(int heads, unsigned seed) {
  gc::Rng rng(seed);
  std::vector<gc::GradInput> inputs = {gc::wrt(rng.uniform({kBatch, kTime, kDim}))};
  gc::append(inputs, gc::attention_weight_inputs(rng, kDim));
  EXPECT_TRUE(gc::gradcheck(
      inputs,
      [heads](const Vars& v) {
        return ops::self_attention(v[0], gc::attention_weights(v, 1, heads));
      },
      [heads](const Refs& r) {
        return ref::self_attention(r[0], gc::ref_attention_weights(r, 1, heads));
      }));
}

TEST(AttentionGrad, OneHeadGradientsForInputAndAllProjections) {
  check_heads(1, 91);
}

TEST(AttentionGrad, FourHeadsGradientsForInputAndAllProjections) {
  check_heads(4, 92);
}

TEST(AttentionGrad, FrozenProjectionsStillPassTheInputGradient) {
  gc::Rng rng(93);
  std::vector<gc::GradInput> inputs = {gc::wrt(rng.uniform({kBatch, kTime, kDim}))};
  gc::append(inputs, gc::attention_weight_inputs(rng, kDim));
  for (size_t i = 1; i < inputs.size(); ++i) inputs[i].requires_grad = false;
  EXPECT_TRUE(gc::gradcheck(
      inputs,
      [](const Vars& v) { return ops::self_attention(v[0], gc::attention_weights(v, 1, 2)); },
      [](const Refs& r) { return ref::self_attention(r[0], gc::ref_attention_weights(r, 1, 2)); }));
}

TEST(AttentionGrad, ProbabilitiesMatchTheReferenceAndSumToOne) {
  gc::Rng rng(94);
  for (int heads : {1, 4}) {
    SCOPED_TRACE(heads);
    std::vector<gc::GradInput> inputs = {gc::wrt(rng.uniform({kBatch, kTime, kDim}))};
    gc::append(inputs, gc::attention_weight_inputs(rng, kDim));
    Vars v;
    Refs r;
    for (const gc::GradInput& in : inputs) {
      v.emplace_back(in.value);
      r.push_back(gc::to_ref(in.value));
    }
    slv::Tensor probs;
    ops::self_attention(v[0], gc::attention_weights(v, 1, heads), &probs);
    ref::RefTensor ref_probs;
    ref::self_attention(r[0], gc::ref_attention_weights(r, 1, heads), &ref_probs);
    ASSERT_EQ(probs.shape, (slv::Shape{kBatch, heads, kTime, kTime}));
    EXPECT_TRUE(gc::forward_matches(probs, ref_probs));
    for (slv::Index row = 0; row < kBatch * heads * kTime; ++row) {
      double total = 0;
      for (slv::Index s = 0; s < kTime; ++s) {
        EXPECT_GE(probs.data[row * kTime + s], 0.f);
        total += probs.data[row * kTime + s];
      }
      EXPECT_NEAR(total, 1.0, 1e-5) << "row " << row;
    }
  }
}

}  // namespace
