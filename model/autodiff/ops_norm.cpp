// Softmax, log-softmax and layer norm over the last axis.
#include <utility>

#include "autodiff/layer_norm_kernel.h"
#include "autodiff/op_helpers.h"
#include "autodiff/ops.h"

namespace slv::ops {

using detail::make_output;
using detail::record_backward;
using detail::should_record;

namespace {
// softmax and log_softmax share the stable forward x - logsumexp(x) per row.
Var row_softmax(const Var& x, bool log_space) {
  const Index d = x.value().dim(-1), rows = x.value().numel() / d;
  const ConstMatrixView xm = x.value().matrix(rows, d);
  const Eigen::ArrayXf row_max = xm.rowwise().maxCoeff().array();
  const RowMatrix shifted = xm.colwise() - row_max.matrix();
  const Eigen::ArrayXf log_total = shifted.array().exp().rowwise().sum().log();
  Tensor y(x.shape());
  y.matrix(rows, d) = shifted.colwise() - log_total.matrix();
  if (!log_space) y.data = y.data.exp();
  const bool rec = should_record({&x});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([x, out, rows, d, log_space] {
      if (!out.has_grad()) return;
      const auto g = std::as_const(out.grad()).matrix(rows, d).array();
      const RowMatrix p = log_space ? RowMatrix(out.value().matrix(rows, d).array().exp().matrix())
                                    : RowMatrix(out.value().matrix(rows, d));
      auto gx = x.grad().matrix(rows, d).array();
      if (log_space) {
        // d log p_i / d x_j = delta_ij - p_j
        const Eigen::ArrayXf total = g.rowwise().sum();
        gx += g - p.array().colwise() * total;
      } else {
        // d p_i / d x_j = p_i (delta_ij - p_j)
        const Eigen::ArrayXf dot = (g * p.array()).rowwise().sum();
        gx += p.array() * (g.colwise() - dot);
      }
    });
  }
  return out;
}
}  // namespace

Var softmax(const Var& x) {
  return row_softmax(x, false);
}
Var log_softmax(const Var& x) {
  return row_softmax(x, true);
}

Var layer_norm(const Var& x, const Var& gamma, const Var& beta, float eps) {
  const Index d = x.value().dim(-1), rows = x.value().numel() / d;
  detail::expect_shape("layer_norm", gamma, {d}, "gamma");
  detail::expect_shape("layer_norm", beta, {d}, "beta");
  auto cache = std::make_shared<detail::LayerNormCache>();
  RowMatrix y;
  detail::layer_norm_forward(x.value().matrix(rows, d), gamma.value().data, beta.value().data, eps,
                             y, *cache);
  const bool rec = should_record({&x, &gamma, &beta});
  Var out = make_output(Tensor(x.shape(), Eigen::Map<Eigen::ArrayXf>(y.data(), y.size())), rec);
  if (rec) {
    record_backward([x, gamma, beta, out, cache, rows, d] {
      if (!out.has_grad()) return;
      const RowMatrix gy = std::as_const(out.grad()).matrix(rows, d);
      RowMatrix gx;
      if (x.requires_grad()) gx = RowMatrix::Zero(rows, d);
      detail::layer_norm_backward(gy, gamma.value().data, *cache, x.requires_grad() ? &gx : nullptr,
                                  gamma.requires_grad() ? &gamma.grad().data : nullptr,
                                  beta.requires_grad() ? &beta.grad().data : nullptr);
      if (x.requires_grad()) x.grad().matrix(rows, d) += gx;
    });
  }
  return out;
}

}  // namespace slv::ops
