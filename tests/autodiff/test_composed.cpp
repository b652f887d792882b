// Composed checks: whole layers built from the float32 ops against the same
// composition of the float64 references. They catch what single-op checks
// cannot: gradient accumulation across uses, tape ordering over many steps,
// and numerical range problems that only appear in realistic chains.
#include <gtest/gtest.h>

#include <cmath>

#include "autodiff/gradcheck.h"
#include "autodiff/layers.h"

namespace {

using gc::Refs;
using gc::Vars;
using slv::Tensor;
using slv::Var;
namespace ops = slv::ops;

// ---- 3-layer LN-LSTM unrolled over 5 steps ---------------------------------

constexpr int kLayers = 3, kSteps = 5;
constexpr slv::Index kBatch = 2, kIn = 3, kHidden = 4;

// Input layout: x_0 .. x_4, then (h0, c0) per layer, then 9 weights per layer.
constexpr size_t kStateAt = kSteps, kWeightsAt = kSteps + 2 * kLayers;

// Outputs: the top layer's h at every step, then every layer's final c (so
// each layer's c path gets its own cotangent).
template <typename State, typename Cell, typename Weights>
std::vector<decltype(State::h)> unroll(const std::vector<decltype(State::h)>& in, Cell cell,
                                       Weights weights) {
  std::vector<State> state;
  for (int l = 0; l < kLayers; ++l)
    state.push_back({in[kStateAt + 2 * l], in[kStateAt + 2 * l + 1]});
  std::vector<decltype(State::h)> out;
  for (int t = 0; t < kSteps; ++t) {
    auto feed = in[t];
    for (int l = 0; l < kLayers; ++l) {
      state[l] = cell(feed, state[l], weights(in, kWeightsAt + l * gc::kLstmWeightCount));
      feed = state[l].h;  // layer l's h feeds layer l + 1
    }
    out.push_back(feed);
  }
  for (int l = 0; l < kLayers; ++l) out.push_back(state[l].c);
  return out;
}

TEST(ComposedGrad, ThreeLayerLnLstmUnrolledFiveSteps) {
  gc::Rng rng(201);
  std::vector<gc::GradInput> inputs;
  for (int t = 0; t < kSteps; ++t) inputs.push_back(gc::wrt(rng.uniform({kBatch, kIn})));
  for (int l = 0; l < kLayers; ++l) {
    inputs.push_back(gc::wrt(rng.uniform({kBatch, kHidden})));  // h0
    inputs.push_back(gc::wrt(rng.uniform({kBatch, kHidden})));  // c0
  }
  for (int l = 0; l < kLayers; ++l) {
    gc::append(inputs, gc::lstm_weight_inputs(rng, l == 0 ? kIn : kHidden, kHidden));
  }
  EXPECT_TRUE(gc::gradcheck_multi(
      inputs,
      [](const Vars& v) {
        return unroll<ops::LstmState>(
            v,
            [](const Var& x, const ops::LstmState& s, const ops::LstmWeights& w) {
              return ops::lstm_cell(x, s, w);
            },
            gc::lstm_weights);
      },
      [](const Refs& r) {
        return unroll<ref::LstmState>(
            r,
            [](const ref::RefTensor& x, const ref::LstmState& s, const ref::LstmWeights& w) {
              return ref::lstm_cell(x, s, w);
            },
            gc::ref_lstm_weights);
      }));
}

// ---- Post-norm transformer encoder layer (PyTorch nn.TransformerEncoderLayer) ----
//   x1 = LN(x + SelfAttn(x)); out = LN(x1 + Linear2(leaky_relu(Linear1(x1))))

constexpr slv::Index kTime = 4, kModel = 8, kFeedForward = 16;
constexpr int kHeads = 2;
constexpr float kSlope = 0.01f;
// x, 4 attention weights, ln1 (gamma, beta), linear1 (w, b), linear2 (w, b), ln2 (gamma, beta).
constexpr size_t kLn1 = 1 + gc::kAttentionWeightCount, kLin1 = kLn1 + 2, kLin2 = kLin1 + 2,
                 kLn2 = kLin2 + 2;

TEST(ComposedGrad, PostNormTransformerEncoderLayer) {
  gc::Rng rng(202);
  std::vector<gc::GradInput> inputs = {gc::wrt(rng.uniform({kBatch, kTime, kModel}))};
  gc::append(inputs, gc::attention_weight_inputs(rng, kModel));
  gc::append(inputs,
             {gc::wrt(rng.uniform({kModel}, .5f, 1.5f)), gc::wrt(rng.uniform({kModel}, -.3f, .3f)),
              gc::wrt(rng.uniform({kFeedForward, kModel}, -.5f, .5f)),
              gc::wrt(rng.uniform({kFeedForward}, -.3f, .3f)),
              gc::wrt(rng.uniform({kModel, kFeedForward}, -.4f, .4f)),
              gc::wrt(rng.uniform({kModel}, -.3f, .3f)), gc::wrt(rng.uniform({kModel}, .5f, 1.5f)),
              gc::wrt(rng.uniform({kModel}, -.3f, .3f))});
  EXPECT_TRUE(gc::gradcheck(
      inputs,
      [](const Vars& v) {
        const Var x1 = ops::layer_norm(
            ops::add(v[0], ops::self_attention(v[0], gc::attention_weights(v, 1, kHeads))), v[kLn1],
            v[kLn1 + 1]);
        const Var ff = ops::linear(ops::leaky_relu(ops::linear(x1, v[kLin1], v[kLin1 + 1]), kSlope),
                                   v[kLin2], v[kLin2 + 1]);
        return ops::layer_norm(ops::add(x1, ff), v[kLn2], v[kLn2 + 1]);
      },
      [](const Refs& r) {
        const ref::RefTensor x1 = ref::layer_norm(
            ref::add(r[0], ref::self_attention(r[0], gc::ref_attention_weights(r, 1, kHeads))),
            r[kLn1], r[kLn1 + 1]);
        const ref::RefTensor ff =
            ref::linear(ref::leaky_relu(ref::linear(x1, r[kLin1], &r[kLin1 + 1]), kSlope), r[kLin2],
                        &r[kLin2 + 1]);
        return ref::layer_norm(ref::add(x1, ff), r[kLn2], r[kLn2 + 1]);
      }));
}

// ---- SARNN-style image path -------------------------------------------------------
// conv2d -> spatial_softmax -> gaussian_heatmap -> heatmap * features -> conv_transpose2d

TEST(ComposedGrad, ConvSpatialSoftmaxHeatmapDeconvChain) {
  gc::Rng rng(203);
  constexpr slv::Index H = 7, W = 8, K = 3, Ho = H - K + 1, Wo = W - K + 1;
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({2, 2, H, W})), gc::wrt(rng.uniform({3, 2, K, K}, -.5f, .5f)),
       gc::wrt(rng.uniform({3}, -.2f, .2f)), gc::wrt(rng.uniform({3, 2, K, K}, -.5f, .5f)),
       gc::wrt(rng.uniform({2}, -.2f, .2f))},
      [](const Vars& v) {
        const Var features = ops::conv2d(v[0], v[1], v[2]);
        const Var heat = ops::gaussian_heatmap(ops::spatial_softmax(features, 0.5f), Ho, Wo, 0.1f);
        return ops::conv_transpose2d(ops::mul(heat, features), v[3], v[4]);
      },
      [](const Refs& r) {
        const ref::RefTensor features = ref::conv2d(r[0], r[1], &r[2]);
        const ref::RefTensor heat =
            ref::gaussian_heatmap(ref::spatial_softmax(features, 0.5), Ho, Wo, 0.1);
        return ref::conv_transpose2d(ref::mul(heat, features), r[3], &r[4]);
      }));
}

// ---- WKV over 64 tokens with large decays and keys -----------------------------------

constexpr slv::Index kWkvBatch = 2, kWkvTime = 64, kWkvChannels = 3;

// time_decay in [3, 5] (w = -exp(time_decay) in [-148, -20]); keys in [-60, 60]
// with every 8th token's key in [90, 100], beyond float32's exp limit (88.7),
// so the unstabilised formula overflows; u in [-1, 1], v in [-1, 1].
struct LargeWkvInputs {
  Tensor time_decay, u, k, v;
};
LargeWkvInputs large_wkv_inputs() {
  gc::Rng rng(204);
  LargeWkvInputs in{rng.uniform({kWkvChannels}, 3.f, 5.f), rng.uniform({kWkvChannels}),
                    rng.uniform({kWkvBatch, kWkvTime, kWkvChannels}, -60.f, 60.f),
                    rng.uniform({kWkvBatch, kWkvTime, kWkvChannels})};
  const Tensor big = rng.uniform({kWkvBatch, kWkvTime, kWkvChannels}, 90.f, 100.f);
  for (slv::Index b = 0; b < kWkvBatch; ++b)
    for (slv::Index t = 3; t < kWkvTime; t += 8)
      for (slv::Index c = 0; c < kWkvChannels; ++c) {
        const slv::Index i = (b * kWkvTime + t) * kWkvChannels + c;
        in.k.data[i] = big.data[i];
      }
  return in;
}

// The textbook recurrence in float32, without the max-subtraction.
Tensor naive_wkv_float(const Tensor& w, const Tensor& u, const Tensor& k, const Tensor& v) {
  const slv::Index B = k.shape[0], T = k.shape[1], C = k.shape[2];
  Tensor y(k.shape);
  for (slv::Index b = 0; b < B; ++b)
    for (slv::Index c = 0; c < C; ++c) {
      float a = 0, d = 0;
      for (slv::Index t = 0; t < T; ++t) {
        const slv::Index i = (b * T + t) * C + c;
        const float e_uk = std::exp(u.data[c] + k.data[i]), e_k = std::exp(k.data[i]);
        y.data[i] = (a + e_uk * v.data[i]) / (d + e_uk);
        a = std::exp(w.data[c]) * a + e_k * v.data[i];
        d = std::exp(w.data[c]) * d + e_k;
      }
    }
  return y;
}

Tensor decay_of(const Tensor& time_decay) {
  Tensor w = time_decay;
  w.data = -w.data.exp();
  return w;
}

TEST(ComposedWkv, NaiveFloat32FormulaOverflowsOnTheLargeInputs) {
  // Makes sure the next test exercises the stabilisation at all.
  const LargeWkvInputs in = large_wkv_inputs();
  const Tensor naive = naive_wkv_float(decay_of(in.time_decay), in.u, in.k, in.v);
  EXPECT_FALSE(naive.data.isFinite().all()) << "the inputs are not large enough";
  // And the stable kernel stays finite on the same inputs.
  const Tensor y =
      ops::wkv(Var(decay_of(in.time_decay)), Var(in.u), Var(in.k), Var(in.v)).y.value();
  EXPECT_TRUE(y.data.isFinite().all());
}

TEST(ComposedWkv, LargeDecaysAndKeysOver64TokensStayFiniteAndMatch) {
  const LargeWkvInputs in = large_wkv_inputs();
  // w = -exp(time_decay) through the ops, so the gradient reaches time_decay.
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(in.time_decay), gc::wrt(in.u), gc::wrt(in.k), gc::wrt(in.v)},
      [](const Vars& v) {
        const ops::WkvResult out = ops::wkv(ops::scale(ops::exp(v[0]), -1.f), v[1], v[2], v[3]);
        EXPECT_TRUE(out.y.value().data.isFinite().all());
        EXPECT_TRUE(out.state.data.isFinite().all());
        return out.y;
      },
      [](const Refs& r) {
        return ref::wkv(ref::scale(ref::exp(r[0]), -1.0), r[1], r[2], r[3]).y;
      }));
}

TEST(ComposedWkv, LargeInputsFinalStateMatchesTheReference) {
  const LargeWkvInputs in = large_wkv_inputs();
  const Tensor w = decay_of(in.time_decay);
  const ops::WkvResult out = ops::wkv(Var(w), Var(in.u), Var(in.k), Var(in.v));
  const ref::WkvResult expected =
      ref::wkv(gc::to_ref(w), gc::to_ref(in.u), gc::to_ref(in.k), gc::to_ref(in.v));
  EXPECT_TRUE(gc::wkv_state_matches(out.state, expected.state));
  // Feeding that state into a second call matches one reference call over both halves.
  const ref::RefTensor carried = gc::to_ref(out.state);
  const ref::WkvResult again =
      ref::wkv(gc::to_ref(w), gc::to_ref(in.u), gc::to_ref(in.k), gc::to_ref(in.v), &carried);
  const Tensor y2 = ops::wkv(Var(w), Var(in.u), Var(in.k), Var(in.v), Var(out.state)).y.value();
  EXPECT_TRUE(gc::forward_matches(y2, again.y));
}

TEST(ComposedWkv, LargeInputsWithInitialStateGradients) {
  // A carried state with a large log scale, as after a long prompt.
  const LargeWkvInputs in = large_wkv_inputs();
  const Tensor w = decay_of(in.time_decay);
  Tensor state = ops::wkv(Var(w), Var(in.u), Var(in.k), Var(in.v)).state;
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(w), gc::wrt(in.u), gc::wrt(in.k), gc::wrt(in.v), gc::wrt(state)},
      [](const Vars& v) { return ops::wkv(v[0], v[1], v[2], v[3], v[4]).y; },
      [](const Refs& r) { return ref::wkv(r[0], r[1], r[2], r[3], &r[4]).y; }));
}

}  // namespace
