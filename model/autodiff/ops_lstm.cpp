// The layer-normalised LSTM cell (Ba et al. 2016), fused into one op: its
// forward keeps the few intermediates the backward needs, and the backward
// runs the chain rule through the gates, the three layer norms and the two
// input projections by hand.
#include <utility>

#include "autodiff/layer_norm_kernel.h"
#include "autodiff/op_helpers.h"
#include "autodiff/ops.h"

namespace slv::ops {
namespace {

using detail::LayerNormCache;
using detail::make_output;
using detail::record_backward;
using detail::should_record;

RowMatrix sigmoid_of(const RowMatrix& z) {
  return (1.0f / (1.0f + (-z.array()).exp())).matrix();
}

struct LstmCache {
  LayerNormCache ln_ih, ln_hh, ln_cell;
  RowMatrix i, f, g, o;  // gate activations [B, H]
  RowMatrix tanh_cell;   // tanh(LN(c')) [B, H]
};

}  // namespace

LstmState lstm_cell(const Var& x, const LstmState& state, const LstmWeights& w) {
  const char* op = "lstm_cell";
  detail::expect_rank(op, x, 2, "x");
  detail::expect_rank(op, w.w_hh, 2, "w_hh");
  const Index batch = x.shape()[0], in = x.shape()[1], hidden = w.w_hh.shape()[1],
              gates = 4 * hidden;
  detail::expect_shape(op, w.w_ih, {gates, in}, "w_ih");
  detail::expect_shape(op, w.w_hh, {gates, hidden}, "w_hh");
  detail::expect_shape(op, w.bias, {gates}, "bias");
  detail::expect_shape(op, w.ln_ih_gamma, {gates}, "ln_ih_gamma");
  detail::expect_shape(op, w.ln_ih_beta, {gates}, "ln_ih_beta");
  detail::expect_shape(op, w.ln_hh_gamma, {gates}, "ln_hh_gamma");
  detail::expect_shape(op, w.ln_hh_beta, {gates}, "ln_hh_beta");
  detail::expect_shape(op, w.ln_cell_gamma, {hidden}, "ln_cell_gamma");
  detail::expect_shape(op, w.ln_cell_beta, {hidden}, "ln_cell_beta");
  detail::expect_shape(op, state.h, {batch, hidden}, "h");
  detail::expect_shape(op, state.c, {batch, hidden}, "c");

  auto cache = std::make_shared<LstmCache>();
  const ConstMatrixView xm = x.value().matrix(batch, in);
  const ConstMatrixView hm = state.h.value().matrix(batch, hidden);
  const ConstMatrixView cm = state.c.value().matrix(batch, hidden);
  RowMatrix from_x, from_h;
  detail::layer_norm_forward(xm * w.w_ih.value().matrix(gates, in).transpose(),
                             w.ln_ih_gamma.value().data, w.ln_ih_beta.value().data, 1e-5f, from_x,
                             cache->ln_ih);
  detail::layer_norm_forward(hm * w.w_hh.value().matrix(gates, hidden).transpose(),
                             w.ln_hh_gamma.value().data, w.ln_hh_beta.value().data, 1e-5f, from_h,
                             cache->ln_hh);
  RowMatrix pre = from_x + from_h;
  pre.rowwise() += w.bias.value().data.matrix().transpose();
  cache->i = sigmoid_of(pre.middleCols(0, hidden));
  cache->f = sigmoid_of(pre.middleCols(hidden, hidden));
  cache->g = pre.middleCols(2 * hidden, hidden).array().tanh().matrix();
  cache->o = sigmoid_of(pre.middleCols(3 * hidden, hidden));
  RowMatrix c_next = (cache->f.array() * cm.array() + cache->i.array() * cache->g.array()).matrix();
  RowMatrix cell_norm;
  detail::layer_norm_forward(c_next, w.ln_cell_gamma.value().data, w.ln_cell_beta.value().data,
                             1e-5f, cell_norm, cache->ln_cell);
  cache->tanh_cell = cell_norm.array().tanh().matrix();
  RowMatrix h_next = (cache->o.array() * cache->tanh_cell.array()).matrix();

  const bool rec = should_record({&x, &state.h, &state.c, &w.w_ih, &w.w_hh, &w.bias, &w.ln_ih_gamma,
                                  &w.ln_ih_beta, &w.ln_hh_gamma, &w.ln_hh_beta, &w.ln_cell_gamma,
                                  &w.ln_cell_beta});
  auto to_tensor = [&](const RowMatrix& m) {
    return Tensor({batch, hidden}, Eigen::Map<const Eigen::ArrayXf>(m.data(), m.size()));
  };
  LstmState next{make_output(to_tensor(h_next), rec), make_output(to_tensor(c_next), rec)};
  if (rec) {
    record_backward([x, state, w, next, cache, batch, in, hidden, gates] {
      if (!next.h.has_grad() && !next.c.has_grad()) return;
      const LstmCache& k = *cache;
      RowMatrix gh = RowMatrix::Zero(batch, hidden), gc = RowMatrix::Zero(batch, hidden);
      if (next.h.has_grad()) gh = std::as_const(next.h.grad()).matrix(batch, hidden);
      if (next.c.has_grad()) gc = std::as_const(next.c.grad()).matrix(batch, hidden);
      // h' = o * tanh(LN(c')): back into o and, through the cell norm, into c'.
      const RowMatrix g_o = (gh.array() * k.tanh_cell.array()).matrix();
      const RowMatrix g_cell_norm =
          (gh.array() * k.o.array() * (1.0f - k.tanh_cell.array().square())).matrix();
      detail::layer_norm_backward(
          g_cell_norm, w.ln_cell_gamma.value().data, k.ln_cell, &gc,
          w.ln_cell_gamma.requires_grad() ? &w.ln_cell_gamma.grad().data : nullptr,
          w.ln_cell_beta.requires_grad() ? &w.ln_cell_beta.grad().data : nullptr);
      // c' = f * c + i * g, then through the gate nonlinearities.
      RowMatrix g_pre(batch, gates);
      g_pre.middleCols(0, hidden) =
          (gc.array() * k.g.array() * k.i.array() * (1.0f - k.i.array())).matrix();
      if (state.c.requires_grad()) {
        state.c.grad().matrix(batch, hidden) += (gc.array() * k.f.array()).matrix();
      }
      const ConstMatrixView cm = state.c.value().matrix(batch, hidden);
      g_pre.middleCols(hidden, hidden) =
          (gc.array() * cm.array() * k.f.array() * (1.0f - k.f.array())).matrix();
      g_pre.middleCols(2 * hidden, hidden) =
          (gc.array() * k.i.array() * (1.0f - k.g.array().square())).matrix();
      g_pre.middleCols(3 * hidden, hidden) =
          (g_o.array() * k.o.array() * (1.0f - k.o.array())).matrix();
      if (w.bias.requires_grad()) w.bias.grad().data += g_pre.colwise().sum().transpose().array();
      // Both branches: layer norm, then the projection's input and weight gradients.
      auto branch = [&](const LayerNormCache& ln, const Var& gamma, const Var& beta,
                        const Var& weight, const Var& input, Index input_size) {
        const bool need_input = input.requires_grad(), need_weight = weight.requires_grad();
        if (!need_input && !need_weight && !gamma.requires_grad() && !beta.requires_grad()) return;
        RowMatrix g_proj = RowMatrix::Zero(batch, gates);
        detail::layer_norm_backward(g_pre, gamma.value().data, ln, &g_proj,
                                    gamma.requires_grad() ? &gamma.grad().data : nullptr,
                                    beta.requires_grad() ? &beta.grad().data : nullptr);
        if (need_input) {
          input.grad().matrix(batch, input_size).noalias() +=
              g_proj * weight.value().matrix(gates, input_size);
        }
        if (need_weight) {
          weight.grad().matrix(gates, input_size).noalias() +=
              g_proj.transpose() * input.value().matrix(batch, input_size);
        }
      };
      branch(k.ln_ih, w.ln_ih_gamma, w.ln_ih_beta, w.w_ih, x, in);
      branch(k.ln_hh, w.ln_hh_gamma, w.ln_hh_beta, w.w_hh, state.h, hidden);
    });
  }
  return next;
}

}  // namespace slv::ops
