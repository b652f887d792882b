// Multi-head self-attention (no mask), fused: the QKV projection, per-head
// scaled dot-product attention and the output projection in one op.
#include <cmath>
#include <utility>

#include "autodiff/op_helpers.h"
#include "autodiff/ops.h"

namespace slv::ops {
namespace {

using detail::make_output;
using detail::record_backward;
using detail::should_record;

struct AttentionCache {
  RowMatrix qkv;                     // [B*T, 3D]
  std::vector<RowMatrix> attention;  // per (batch, head): softmax weights [T, T]
  RowMatrix heads;                   // concatenated head outputs [B*T, D]
};

}  // namespace

Var self_attention(const Var& x, const AttentionWeights& w, Tensor* probabilities) {
  const char* op = "self_attention";
  detail::expect_rank(op, x, 3, "x");
  const Index batch = x.shape()[0], steps = x.shape()[1], d = x.shape()[2];
  if (w.heads < 1 || d % w.heads != 0) detail::shape_error(op, "width must divide into the heads");
  detail::expect_shape(op, w.w_qkv, {3 * d, d}, "w_qkv");
  detail::expect_shape(op, w.b_qkv, {3 * d}, "b_qkv");
  detail::expect_shape(op, w.w_out, {d, d}, "w_out");
  detail::expect_shape(op, w.b_out, {d}, "b_out");
  const Index heads = w.heads, dh = d / heads, rows = batch * steps;
  const float scale = 1.0f / std::sqrt(static_cast<float>(dh));

  auto cache = std::make_shared<AttentionCache>();
  const ConstMatrixView xm = x.value().matrix(rows, d);
  cache->qkv.noalias() = xm * w.w_qkv.value().matrix(3 * d, d).transpose();
  cache->qkv.rowwise() += w.b_qkv.value().data.matrix().transpose();
  cache->heads.resize(rows, d);
  cache->attention.resize(batch * heads);
  if (probabilities) *probabilities = Tensor({batch, heads, steps, steps});
  for (Index b = 0; b < batch; ++b) {
    for (Index hd = 0; hd < heads; ++hd) {
      const auto q = cache->qkv.block(b * steps, hd * dh, steps, dh);
      const auto k = cache->qkv.block(b * steps, d + hd * dh, steps, dh);
      const auto v = cache->qkv.block(b * steps, 2 * d + hd * dh, steps, dh);
      RowMatrix& p = cache->attention[b * heads + hd];
      p.noalias() = (q * k.transpose()) * scale;
      const Eigen::VectorXf row_max = p.rowwise().maxCoeff();
      p = (p.colwise() - row_max).array().exp().matrix();
      p.array().colwise() /= p.rowwise().sum().array();
      cache->heads.block(b * steps, hd * dh, steps, dh).noalias() = p * v;
      if (probabilities) {
        probabilities->matrix(batch * heads * steps, steps)
            .middleRows((b * heads + hd) * steps, steps) = p;
      }
    }
  }
  Tensor y({batch, steps, d});
  MatrixView ym = y.matrix(rows, d);
  ym.noalias() = cache->heads * w.w_out.value().matrix(d, d).transpose();
  ym.rowwise() += w.b_out.value().data.matrix().transpose();

  const bool rec = should_record({&x, &w.w_qkv, &w.b_qkv, &w.w_out, &w.b_out});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([x, w, out, cache, batch, steps, d, heads, dh, rows, scale] {
      if (!out.has_grad()) return;
      const ConstMatrixView gy = std::as_const(out.grad()).matrix(rows, d);
      if (w.w_out.requires_grad())
        w.w_out.grad().matrix(d, d).noalias() += gy.transpose() * cache->heads;
      if (w.b_out.requires_grad()) w.b_out.grad().data += gy.colwise().sum().transpose().array();
      const bool need_qkv = x.requires_grad() || w.w_qkv.requires_grad() || w.b_qkv.requires_grad();
      if (!need_qkv) return;
      const RowMatrix g_heads = gy * w.w_out.value().matrix(d, d);
      RowMatrix g_qkv(rows, 3 * d);
      for (Index b = 0; b < batch; ++b) {
        for (Index hd = 0; hd < heads; ++hd) {
          const auto q = cache->qkv.block(b * steps, hd * dh, steps, dh);
          const auto k = cache->qkv.block(b * steps, d + hd * dh, steps, dh);
          const auto v = cache->qkv.block(b * steps, 2 * d + hd * dh, steps, dh);
          const RowMatrix& p = cache->attention[b * heads + hd];
          const auto g_out = g_heads.block(b * steps, hd * dh, steps, dh);
          // Through out = p v, then the row softmax, then scores = q k^T * scale.
          RowMatrix g_p = g_out * v.transpose();
          const Eigen::VectorXf dot = (g_p.array() * p.array()).rowwise().sum().matrix();
          RowMatrix g_scores = (p.array() * (g_p.colwise() - dot).array()).matrix() * scale;
          g_qkv.block(b * steps, hd * dh, steps, dh).noalias() = g_scores * k;
          g_qkv.block(b * steps, d + hd * dh, steps, dh).noalias() = g_scores.transpose() * q;
          g_qkv.block(b * steps, 2 * d + hd * dh, steps, dh).noalias() = p.transpose() * g_out;
        }
      }
      if (x.requires_grad())
        x.grad().matrix(rows, d).noalias() += g_qkv * w.w_qkv.value().matrix(3 * d, d);
      if (w.w_qkv.requires_grad()) {
        w.w_qkv.grad().matrix(3 * d, d).noalias() += g_qkv.transpose() * x.value().matrix(rows, d);
      }
      if (w.b_qkv.requires_grad()) w.b_qkv.grad().data += g_qkv.colwise().sum().transpose().array();
    });
  }
  return out;
}

}  // namespace slv::ops
