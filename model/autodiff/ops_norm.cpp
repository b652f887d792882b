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
// Row-wise max-shifted log-sum-exp, the stable core of both softmaxes.
Eigen::ArrayXf row_logsumexp(const ConstMatrixView& x) {
  const Eigen::ArrayXf row_max = x.rowwise().maxCoeff().array();
  const RowMatrix shifted = x.colwise() - row_max.matrix();
  return row_max + shifted.array().exp().rowwise().sum().log();
}
}  // namespace

Var softmax(const Var& x) {
  const Index d = x.value().dim(-1), rows = x.value().numel() / d;
  Tensor y(x.shape());
  const ConstMatrixView xm = x.value().matrix(rows, d);
  y.matrix(rows, d) = (xm.colwise() - row_logsumexp(xm).matrix()).array().exp().matrix();
  const bool rec = should_record({&x});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([x, out, rows, d] {
      if (!out.has_grad()) return;
      const auto g = std::as_const(out.grad()).matrix(rows, d).array();
      const auto p = out.value().matrix(rows, d).array();
      const Eigen::ArrayXf dot = (g * p).rowwise().sum();
      x.grad().matrix(rows, d).array() += p * (g.colwise() - dot);
    });
  }
  return out;
}

Var log_softmax(const Var& x) {
  const Index d = x.value().dim(-1), rows = x.value().numel() / d;
  Tensor y(x.shape());
  const ConstMatrixView xm = x.value().matrix(rows, d);
  y.matrix(rows, d) = xm.colwise() - row_logsumexp(xm).matrix();
  const bool rec = should_record({&x});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([x, out, rows, d] {
      if (!out.has_grad()) return;
      const auto g = std::as_const(out.grad()).matrix(rows, d).array();
      const auto p = out.value().matrix(rows, d).array().exp();
      const Eigen::ArrayXf total = g.rowwise().sum();
      x.grad().matrix(rows, d).array() += g - p.colwise() * total;
    });
  }
  return out;
}

Var layer_norm(const Var& x, const Var& gamma, const Var& beta, float eps) {
  const Index d = x.value().dim(-1), rows = x.value().numel() / d;
  detail::expect_shape("layer_norm", gamma, {d}, "gamma");
  detail::expect_shape("layer_norm", beta, {d}, "beta");
  auto cache = std::make_shared<detail::LayerNormCache>();
  RowMatrix y;
  detail::layer_norm_forward(x.value().matrix(rows, d), gamma.value().data, beta.value().data, eps, y, *cache);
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
