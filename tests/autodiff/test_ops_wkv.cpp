// Gradient checks for ops_wkv.cpp (RWKV-4 WKV, stable form) against the
// O(T^2) log-sum-exp reference built from the definition, on moderate values.
// Large decays and keys are in test_composed.cpp.
#include <gtest/gtest.h>

#include <cmath>

#include "autodiff/gradcheck.h"

namespace {

using gc::Refs;
using gc::Vars;
using slv::Tensor;
using slv::Var;
namespace ops = slv::ops;

constexpr slv::Index kBatch = 2, kTime = 6, kChannels = 3;

// w = -exp(time_decay) with time_decay in [-1, 1]: per-step decay in (0.07, 0.69).
Tensor decay(gc::Rng& rng, float lo = -1.f, float hi = 1.f) {
  Tensor w = rng.uniform({kChannels}, lo, hi);
  w.data = -w.data.exp();
  return w;
}

// A valid scaled state (aa, bb, pp): bb > 0, aa / bb a plausible average of v.
Tensor initial_state(gc::Rng& rng, slv::Index batch = kBatch) {
  Tensor s = rng.uniform({batch, 3, kChannels});
  for (slv::Index b = 0; b < batch; ++b)
    for (slv::Index c = 0; c < kChannels; ++c) {
      s.data[(b * 3 + 1) * kChannels + c] = 0.5f + std::abs(s.data[(b * 3 + 1) * kChannels + c]);
    }
  return s;
}

TEST(WkvGrad, EmptyStateGradientsForWUKV) {
  gc::Rng rng(101);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(decay(rng)), gc::wrt(rng.uniform({kChannels})),
       gc::wrt(rng.uniform({kBatch, kTime, kChannels}, -2.f, 2.f)),
       gc::wrt(rng.uniform({kBatch, kTime, kChannels}))},
      [](const Vars& v) { return ops::wkv(v[0], v[1], v[2], v[3]).y; },
      [](const Refs& r) { return ref::wkv(r[0], r[1], r[2], r[3]).y; }));
}

TEST(WkvGrad, InitialStateGradientsForWUKVAndTheState) {
  gc::Rng rng(102);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(decay(rng)), gc::wrt(rng.uniform({kChannels})),
       gc::wrt(rng.uniform({kBatch, kTime, kChannels}, -2.f, 2.f)),
       gc::wrt(rng.uniform({kBatch, kTime, kChannels})), gc::wrt(initial_state(rng))},
      [](const Vars& v) { return ops::wkv(v[0], v[1], v[2], v[3], v[4]).y; },
      [](const Refs& r) { return ref::wkv(r[0], r[1], r[2], r[3], &r[4]).y; }));
}

TEST(WkvGrad, FrozenDecayAndBonusGetNoGradient) {
  gc::Rng rng(103);
  EXPECT_TRUE(gc::gradcheck(
      {gc::fixed(decay(rng)), gc::fixed(rng.uniform({kChannels})),
       gc::wrt(rng.uniform({kBatch, kTime, kChannels}, -2.f, 2.f)),
       gc::wrt(rng.uniform({kBatch, kTime, kChannels})), gc::fixed(initial_state(rng))},
      [](const Vars& v) { return ops::wkv(v[0], v[1], v[2], v[3], v[4]).y; },
      [](const Refs& r) { return ref::wkv(r[0], r[1], r[2], r[3], &r[4]).y; }));
}

TEST(WkvState, FinalStateMatchesTheReferenceWithAndWithoutInitialState) {
  gc::Rng rng(104);
  const Tensor w = decay(rng), u = rng.uniform({kChannels});
  const Tensor k = rng.uniform({kBatch, kTime, kChannels}, -2.f, 2.f);
  const Tensor v = rng.uniform({kBatch, kTime, kChannels});
  const Tensor s0 = initial_state(rng);
  {
    SCOPED_TRACE("empty state");
    const ops::WkvResult out = ops::wkv(Var(w), Var(u), Var(k), Var(v));
    const ref::WkvResult ref_out =
        ref::wkv(gc::to_ref(w), gc::to_ref(u), gc::to_ref(k), gc::to_ref(v));
    EXPECT_TRUE(gc::forward_matches(out.y.value(), ref_out.y));
    EXPECT_TRUE(gc::wkv_state_matches(out.state, ref_out.state));
  }
  {
    SCOPED_TRACE("initial state");
    const ops::WkvResult out = ops::wkv(Var(w), Var(u), Var(k), Var(v), Var(s0));
    const ref::RefTensor ref_s0 = gc::to_ref(s0);
    const ref::WkvResult ref_out =
        ref::wkv(gc::to_ref(w), gc::to_ref(u), gc::to_ref(k), gc::to_ref(v), &ref_s0);
    EXPECT_TRUE(gc::forward_matches(out.y.value(), ref_out.y));
    EXPECT_TRUE(gc::wkv_state_matches(out.state, ref_out.state));
  }
}

TEST(WkvState, ExplicitEmptyStateEqualsUndefinedState) {
  gc::Rng rng(105);
  const Tensor w = decay(rng), u = rng.uniform({kChannels});
  const Tensor k = rng.uniform({kBatch, kTime, kChannels}, -2.f, 2.f);
  const Tensor v = rng.uniform({kBatch, kTime, kChannels});
  Tensor empty({kBatch, 3, kChannels});
  for (slv::Index b = 0; b < kBatch; ++b)
    empty.data.segment((b * 3 + 2) * kChannels, kChannels).setConstant(ops::kWkvEmptyLogScale);
  const Tensor y0 = ops::wkv(Var(w), Var(u), Var(k), Var(v)).y.value();
  const Tensor y1 = ops::wkv(Var(w), Var(u), Var(k), Var(v), Var(empty)).y.value();
  EXPECT_TRUE(gc::forward_matches(y1, gc::to_ref(y0), 1e-6, 1e-7));
}

TEST(WkvGrad, ExplicitEmptyStateGetsAFiniteZeroGradient) {
  // e^pp = 0 for pp = -1e30: the state cannot influence y, so its gradient is
  // exactly representable as 0; an unguarded 0 * inf would make it NaN.
  gc::Rng rng(108);
  Tensor empty({kBatch, 3, kChannels});
  for (slv::Index b = 0; b < kBatch; ++b)
    empty.data.segment((b * 3 + 2) * kChannels, kChannels).setConstant(ops::kWkvEmptyLogScale);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(decay(rng)), gc::wrt(rng.uniform({kChannels})),
       gc::wrt(rng.uniform({kBatch, kTime, kChannels}, -2.f, 2.f)),
       gc::wrt(rng.uniform({kBatch, kTime, kChannels})), gc::wrt(empty)},
      [](const Vars& v) { return ops::wkv(v[0], v[1], v[2], v[3], v[4]).y; },
      [](const Refs& r) { return ref::wkv(r[0], r[1], r[2], r[3], &r[4]).y; }));
}

TEST(WkvState, SplittingTheSequenceAndCarryingTheStateGivesTheSameOutput) {
  gc::Rng rng(106);
  const Tensor w = decay(rng), u = rng.uniform({kChannels});
  const Tensor k = rng.uniform({kBatch, kTime, kChannels}, -2.f, 2.f);
  const Tensor v = rng.uniform({kBatch, kTime, kChannels});
  const ops::WkvResult whole = ops::wkv(Var(w), Var(u), Var(k), Var(v));
  for (slv::Index split : {1, 4}) {
    SCOPED_TRACE(split);
    auto part = [&](const Tensor& t, slv::Index start, slv::Index len) {
      return ops::slice(Var(t), 1, start, len);
    };
    const ops::WkvResult first = ops::wkv(Var(w), Var(u), part(k, 0, split), part(v, 0, split));
    const ops::WkvResult second = ops::wkv(Var(w), Var(u), part(k, split, kTime - split),
                                           part(v, split, kTime - split), Var(first.state));
    const Tensor joined = ops::concat({first.y, second.y}, 1).value();
    EXPECT_TRUE(gc::forward_matches(joined, gc::to_ref(whole.y.value()), 1e-5, 1e-6));
    EXPECT_TRUE(gc::wkv_state_matches(second.state, gc::to_ref(whole.state)));
  }
}

TEST(WkvGrad, GradientFlowsIntoAStateProducedByAnEarlierCall) {
  // The returned state is a plain tensor, but it can be fed back as a Var that
  // requires grad; its gradient must be the reference's.
  gc::Rng rng(107);
  const Tensor w = decay(rng), u = rng.uniform({kChannels});
  const Tensor k = rng.uniform({kBatch, kTime, kChannels}, -2.f, 2.f);
  const Tensor v = rng.uniform({kBatch, kTime, kChannels});
  const Tensor carried = ops::wkv(Var(w), Var(u), Var(k), Var(v)).state;
  EXPECT_TRUE(gc::gradcheck(
      {gc::fixed(w), gc::fixed(u), gc::wrt(rng.uniform({kBatch, 2, kChannels}, -2.f, 2.f)),
       gc::wrt(rng.uniform({kBatch, 2, kChannels})), gc::wrt(carried)},
      [](const Vars& v) { return ops::wkv(v[0], v[1], v[2], v[3], v[4]).y; },
      [](const Refs& r) { return ref::wkv(r[0], r[1], r[2], r[3], &r[4]).y; }));
}

}  // namespace
