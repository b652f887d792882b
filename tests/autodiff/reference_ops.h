// Naive float64 reference implementations of every op in model/autodiff/ops.h.
//
// Written straight from the formulas in ops.h with plain loops and nothing
// shared with model/, so that a gradient check compares the float32 kernels
// against an independent derivation. Speed is irrelevant; clarity is the point.
// The functions compose (the composed checks build whole layers from them).
#pragma once

#include <vector>

namespace ref {

struct RefTensor {
  std::vector<long> shape;
  std::vector<double> data;

  RefTensor() = default;
  // A zero-filled tensor of the given shape.
  explicit RefTensor(std::vector<long> s);
  RefTensor(std::vector<long> s, std::vector<double> d);

  long numel() const { return static_cast<long>(data.size()); }
  int rank() const { return static_cast<int>(shape.size()); }
  // Size of dimension `axis`; negative axes count from the end.
  long dim(int axis) const;
};

long numel(const std::vector<long>& shape);

// ---- Elementwise, NumPy broadcasting --------------------------------------
RefTensor add(const RefTensor& a, const RefTensor& b);
RefTensor sub(const RefTensor& a, const RefTensor& b);
RefTensor mul(const RefTensor& a, const RefTensor& b);
RefTensor scale(const RefTensor& x, double factor);
RefTensor relu(const RefTensor& x);
RefTensor leaky_relu(const RefTensor& x, double negative_slope);
RefTensor squared_relu(const RefTensor& x);
RefTensor sigmoid(const RefTensor& x);
RefTensor tanh(const RefTensor& x);
RefTensor exp(const RefTensor& x);
RefTensor sum(const RefTensor& x);   // shape []
RefTensor mean(const RefTensor& x);  // shape []

// ---- Shape ----------------------------------------------------------------
RefTensor reshape(const RefTensor& x, std::vector<long> shape);  // one -1 allowed
RefTensor concat(const std::vector<RefTensor>& parts, int axis);
RefTensor slice(const RefTensor& x, int axis, long start, long length);

// ---- Linear algebra; an absent bias is nullptr ----------------------------
RefTensor matmul(const RefTensor& a, const RefTensor& b);  // a [..., M, K], b [K, N]
RefTensor linear(const RefTensor& x, const RefTensor& weight, const RefTensor* bias);
RefTensor embedding(const RefTensor& table, const std::vector<int>& ids);  // table [V, C]

// ---- Last-axis softmax and layer norm ---------------------------------------
RefTensor softmax(const RefTensor& x);
RefTensor log_softmax(const RefTensor& x);
RefTensor layer_norm(const RefTensor& x, const RefTensor& gamma, const RefTensor& beta,
                     double eps = 1e-5);

// ---- Convolutions (NCHW, stride 1, no padding) ----------------------------
RefTensor conv2d(const RefTensor& x, const RefTensor& weight, const RefTensor* bias);
RefTensor conv_transpose2d(const RefTensor& x, const RefTensor& weight, const RefTensor* bias);

// ---- Spatial softmax and heatmap (SARNN) ------------------------------------
RefTensor spatial_softmax(const RefTensor& x, double temperature);
RefTensor gaussian_heatmap(const RefTensor& points, long height, long width, double heatmap_size);

// ---- LN-LSTM cell -----------------------------------------------------------
struct LstmWeights {
  RefTensor w_ih, w_hh, bias;
  RefTensor ln_ih_gamma, ln_ih_beta;
  RefTensor ln_hh_gamma, ln_hh_beta;
  RefTensor ln_cell_gamma, ln_cell_beta;
};
struct LstmState {
  RefTensor h, c;
};
LstmState lstm_cell(const RefTensor& x, const LstmState& state, const LstmWeights& w);

// ---- Multi-head self-attention ------------------------------------------------
struct AttentionWeights {
  RefTensor w_qkv, b_qkv, w_out, b_out;
  int heads = 1;
};
// `probabilities`, when given, receives the attention weights [B, heads, T, T].
RefTensor self_attention(const RefTensor& x, const AttentionWeights& w,
                         RefTensor* probabilities = nullptr);

// ---- RWKV-4 WKV from its exact definition (log-sum-exp, no recurrence) --------
struct WkvResult {
  RefTensor y;      // [B, T, C]
  RefTensor state;  // [B, 3, C] = (aa, bb, pp) with pp the largest exponent
};
// `state` (aa, bb, pp) [B, 3, C] or nullptr for the empty state.
WkvResult wkv(const RefTensor& w, const RefTensor& u, const RefTensor& k, const RefTensor& v,
              const RefTensor* state = nullptr);

// ---- Losses -------------------------------------------------------------------
RefTensor mse(const RefTensor& pred, const RefTensor& target, const RefTensor* mask = nullptr);
RefTensor cross_entropy(const RefTensor& logits, const std::vector<int>& targets);

}  // namespace ref
