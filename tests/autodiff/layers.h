// Packing of LSTM and attention weights as gradcheck inputs, shared by the
// per-op and the composed tests. The float32 and float64 sides read the same
// input list at the same offsets, so both compute the same function.
#pragma once

#include <vector>

#include "autodiff/gradcheck.h"

namespace gc {

constexpr int kLstmWeightCount = 9;

// w_ih, w_hh, bias, ln_ih (gamma, beta), ln_hh (gamma, beta), ln_cell (gamma, beta).
inline std::vector<GradInput> lstm_weight_inputs(Rng& rng, slv::Index in, slv::Index hidden,
                                                 bool requires_grad = true) {
  const slv::Index g = 4 * hidden;
  std::vector<slv::Tensor> t = {rng.uniform({g, in}),
                                rng.uniform({g, hidden}),
                                rng.uniform({g}, -.5f, .5f),
                                rng.uniform({g}, .5f, 1.5f),
                                rng.uniform({g}, -.5f, .5f),
                                rng.uniform({g}, .5f, 1.5f),
                                rng.uniform({g}, -.5f, .5f),
                                rng.uniform({hidden}, .5f, 1.5f),
                                rng.uniform({hidden}, -.5f, .5f)};
  std::vector<GradInput> out;
  for (slv::Tensor& x : t) out.push_back({std::move(x), requires_grad});
  return out;
}

inline slv::ops::LstmWeights lstm_weights(const Vars& v, size_t at) {
  return {v[at],     v[at + 1], v[at + 2], v[at + 3], v[at + 4],
          v[at + 5], v[at + 6], v[at + 7], v[at + 8]};
}

inline ref::LstmWeights ref_lstm_weights(const Refs& r, size_t at) {
  return {r[at],     r[at + 1], r[at + 2], r[at + 3], r[at + 4],
          r[at + 5], r[at + 6], r[at + 7], r[at + 8]};
}

constexpr int kAttentionWeightCount = 4;

// w_qkv [3D, D], b_qkv [3D], w_out [D, D], b_out [D].
inline std::vector<GradInput> attention_weight_inputs(Rng& rng, slv::Index d) {
  return {wrt(rng.uniform({3 * d, d}, -.6f, .6f)), wrt(rng.uniform({3 * d}, -.2f, .2f)),
          wrt(rng.uniform({d, d}, -.6f, .6f)), wrt(rng.uniform({d}, -.2f, .2f))};
}

inline slv::ops::AttentionWeights attention_weights(const Vars& v, size_t at, int heads) {
  slv::ops::AttentionWeights w{v[at], v[at + 1], v[at + 2], v[at + 3]};
  w.heads = heads;
  return w;
}

inline ref::AttentionWeights ref_attention_weights(const Refs& r, size_t at, int heads) {
  return {r[at], r[at + 1], r[at + 2], r[at + 3], heads};
}

template <typename T>
void append(std::vector<T>& to, const std::vector<T>& from) {
  to.insert(to.end(), from.begin(), from.end());
}

}  // namespace gc
