// The differentiable ops. Each has a hand-written forward kernel and backward
// kernel (in the ops_*.cpp file named in its section); the backward is recorded
// only when a Tape is recording and some input requires a gradient, and it
// computes the gradient of exactly those inputs that require one.
//
// Layout conventions: row-major, batch first; images NCHW; "rows" means all
// leading dimensions flattened, the last dimension being the feature axis.
// An optional input (a bias) is passed as an undefined Var().
#pragma once

#include <limits>
#include <vector>

#include "autodiff/tape.h"

namespace slv::ops {

// ---- Elementwise binary, NumPy broadcasting (ops_elementwise.cpp) ---------
// Shapes are aligned at the right; a missing or size-1 dimension broadcasts.
Var add(const Var& a, const Var& b);
Var sub(const Var& a, const Var& b);
Var mul(const Var& a, const Var& b);
Var scale(const Var& x, float factor);

// ---- Elementwise unary (ops_elementwise.cpp) ------------------------------
Var relu(const Var& x);
Var leaky_relu(const Var& x, float negative_slope);
Var squared_relu(const Var& x);  // max(x, 0)^2, RWKV's channel-mix key
Var sigmoid(const Var& x);
Var tanh(const Var& x);
Var exp(const Var& x);

// ---- Reductions (ops_elementwise.cpp) -------------------------------------
Var sum(const Var& x);   // shape [] (one value)
Var mean(const Var& x);  // shape []

// ---- Shape (ops_shape.cpp) ------------------------------------------------
// Same data, new shape; one dimension may be -1 (inferred).
Var reshape(const Var& x, Shape shape);
// Joins along `axis`; all other dimensions must agree.
Var concat(const std::vector<Var>& parts, int axis);
// Elements [start, start + length) along `axis`.
Var slice(const Var& x, int axis, Index start, Index length);

// ---- Linear algebra (ops_linear.cpp) --------------------------------------
// a [..., M, K] (leading dims flattened into M) times b [K, N] -> [..., M, N].
Var matmul(const Var& a, const Var& b);
// x [..., in] * weight[out, in]^T + bias[out] -> [..., out] (PyTorch layout).
Var linear(const Var& x, const Var& weight, const Var& bias);
// Rows of table [V, C] picked by ids -> [ids.size(), C]; ids must lie in [0, V).
Var embedding(const Var& table, const std::vector<int>& ids);

// ---- Softmax and normalisation over the last axis (ops_norm.cpp) ----------
Var softmax(const Var& x);
Var log_softmax(const Var& x);
// (x - mean) / sqrt(biased var + eps) * gamma + beta, gamma and beta [D].
Var layer_norm(const Var& x, const Var& gamma, const Var& beta, float eps = 1e-5f);

// ---- Convolutions, NCHW, stride 1, no padding (ops_conv.cpp) ---------------
// x [B, Cin, H, W], weight [Cout, Cin, k, k], bias [Cout] -> [B, Cout, H-k+1, W-k+1].
Var conv2d(const Var& x, const Var& weight, const Var& bias);
// x [B, Cin, H, W], weight [Cin, Cout, k, k] (PyTorch ConvTranspose2d layout),
// bias [Cout] -> [B, Cout, H+k-1, W+k-1].
Var conv_transpose2d(const Var& x, const Var& weight, const Var& bias);

// ---- Attention points (ops_spatial.cpp) -----------------------------------
// x [B, C, H, W] -> points [B, C, 2]: p = softmax over H*W of x / temperature,
// point = (sum p * col/(W-1), sum p * row/(H-1)), i.e. (x, y) in [0, 1] (SARNN);
// a map one pixel wide or high has that coordinate 0.
Var spatial_softmax(const Var& x, float temperature);
// points [B, C, 2] -> [B, C, H, W]:
// exp(-((col/(W-1) - px)^2 + (row/(H-1) - py)^2) / heatmap_size) (SARNN's
// InverseSpatialSoftmax; peak 1, not normalised).
Var gaussian_heatmap(const Var& points, Index height, Index width, float heatmap_size);

// ---- LSTM cell with layer normalisation (ops_lstm.cpp) ---------------------
// Ba et al. 2016, eq. 20-22, with the gate order i, f, g, o of PyTorch:
//   gates = LN(W_ih x; ih) + LN(W_hh h; hh) + bias     (each LN over all 4H)
//   c' = sigmoid(f) * c + sigmoid(i) * tanh(g)
//   h' = sigmoid(o) * tanh(LN(c'; cell))
// All three layer norms use eps = 1e-5.
struct LstmWeights {
  Var w_ih;                         // [4H, In]
  Var w_hh;                         // [4H, H]
  Var bias;                         // [4H]
  Var ln_ih_gamma, ln_ih_beta;      // [4H]
  Var ln_hh_gamma, ln_hh_beta;      // [4H]
  Var ln_cell_gamma, ln_cell_beta;  // [H]
};
struct LstmState {
  Var h;  // [B, H]
  Var c;  // [B, H]
};
LstmState lstm_cell(const Var& x, const LstmState& state, const LstmWeights& w);

// ---- Multi-head self-attention (ops_attention.cpp) ------------------------
// x [B, T, D] -> [B, T, D]. q, k, v = split(x W_qkv^T + b_qkv) into `heads`
// heads of width D/heads; softmax(q k^T / sqrt(D/heads)) v per head; the heads
// concatenated and projected by W_out, b_out. No mask (encoder).
struct AttentionWeights {
  Var w_qkv;  // [3D, D], rows: q then k then v
  Var b_qkv;  // [3D]
  Var w_out;  // [D, D]
  Var b_out;  // [D]
  int heads = 1;
};
// When `probabilities` is given it receives the attention weights [B, heads, T, T].
Var self_attention(const Var& x, const AttentionWeights& w, Tensor* probabilities = nullptr);

// ---- RWKV-4 WKV, numerically stable form (ops_wkv.cpp) --------------------
// w [C] (the per-step log decay, w = -exp(time_decay) < 0), u [C] (time_first),
// k, v [B, T, C]; optional initial state [B, 3, C] holding (aa, bb, pp) with
// the real numerator a = aa*e^pp and denominator b = bb*e^pp; an undefined
// state means aa = bb = 0, pp = -1e30. Returns y [B, T, C] and the state after
// the last token (a plain tensor: chains of WKV calls are differentiable
// through their inputs, not through the returned state).
struct WkvResult {
  Var y;
  Tensor state;  // [B, 3, C]
};
WkvResult wkv(const Var& w, const Var& u, const Var& k, const Var& v, const Var& state = Var());
constexpr float kWkvEmptyLogScale = -1e30f;  // pp of the empty state

// ---- Losses (ops_loss.cpp) ------------------------------------------------
// Mean of (pred - target)^2; with a mask (pred's shape, weights >= 0) the sum
// of mask * (pred - target)^2 divided by the sum of the mask (0 when the mask
// is all zero). Shape [].
Var mse(const Var& pred, const Var& target, const Tensor* mask = nullptr);
// logits [..., V]; targets one id per row, an id < 0 marks padding. Mean over
// the non-padding rows of -log softmax(logits)[target]; 0 when every row is
// padding. Shape []. A row whose loss exceeds `cap` counts as `cap` and gets
// no gradient (a truncated loss).
Var cross_entropy(const Var& logits, const std::vector<int>& targets,
                  float cap = std::numeric_limits<float>::infinity());

}  // namespace slv::ops
