// Matrix products: matmul and linear (Eigen GEMMs on row-major views).
#include <utility>

#include "autodiff/op_helpers.h"
#include "autodiff/skinny_gemm.h"
#include "autodiff/ops.h"

namespace slv::ops {

using detail::make_output;
using detail::record_backward;
using detail::should_record;

Var matmul(const Var& a, const Var& b) {
  detail::expect_rank("matmul", b, 2, "b");
  if (a.value().rank() < 2) detail::shape_error("matmul", "a must have rank >= 2");
  const Index k = b.shape()[0], n = b.shape()[1];
  if (a.value().dim(-1) != k) {
    detail::shape_error("matmul", "inner dimensions differ: " + to_string(a.shape()) + " x " +
                                      to_string(b.shape()));
  }
  const Index m = a.value().numel() / k;
  Shape out_shape = a.shape();
  out_shape.back() = n;
  Tensor y(out_shape);
  y.matrix(m, n).noalias() = a.value().matrix(m, k) * b.value().matrix(k, n);
  const bool rec = should_record({&a, &b});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([a, b, out, m, k, n] {
      if (!out.has_grad()) return;
      ConstMatrixView gy = std::as_const(out.grad()).matrix(m, n);
      if (a.requires_grad())
        a.grad().matrix(m, k).noalias() += gy * b.value().matrix(k, n).transpose();
      if (b.requires_grad())
        b.grad().matrix(k, n).noalias() += a.value().matrix(m, k).transpose() * gy;
    });
  }
  return out;
}

Var linear(const Var& x, const Var& weight, const Var& bias) {
  detail::expect_rank("linear", weight, 2, "weight");
  const Index out_features = weight.shape()[0], in_features = weight.shape()[1];
  if (x.value().rank() < 1 || x.value().dim(-1) != in_features) {
    detail::shape_error("linear", "input " + to_string(x.shape()) + " does not match weight " +
                                      to_string(weight.shape()));
  }
  if (bias.defined()) detail::expect_shape("linear", bias, {out_features}, "bias");
  const Index rows = x.value().numel() / in_features;
  Shape out_shape = x.shape();
  out_shape.back() = out_features;
  Tensor y(out_shape);
  MatrixView ym = y.matrix(rows, out_features);
  if (detail::use_skinny(rows, out_features, in_features)) {
    detail::skinny_times_transposed(x.value().ptr(), rows, weight.value().ptr(), out_features,
                                    in_features, y.ptr());
  } else {
    ym.noalias() = x.value().matrix(rows, in_features) *
                   weight.value().matrix(out_features, in_features).transpose();
  }
  if (bias.defined()) ym.rowwise() += bias.value().data.matrix().transpose();
  const bool rec = should_record({&x, &weight, &bias});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([x, weight, bias, out, rows, in_features, out_features] {
      if (!out.has_grad()) return;
      ConstMatrixView gy = std::as_const(out.grad()).matrix(rows, out_features);
      if (x.requires_grad() && detail::use_skinny(rows, out_features, in_features)) {
        detail::skinny_times_add(gy.data(), rows, weight.value().ptr(), out_features, in_features,
                                 x.grad().ptr());
      } else if (x.requires_grad()) {
        x.grad().matrix(rows, in_features).noalias() +=
            gy * weight.value().matrix(out_features, in_features);
      }
      if (weight.requires_grad()) {
        weight.grad().matrix(out_features, in_features).noalias() +=
            gy.transpose() * x.value().matrix(rows, in_features);
      }
      if (bias.requires_grad()) bias.grad().data += gy.colwise().sum().transpose().array();
    });
  }
  return out;
}

Var embedding(const Var& table, const std::vector<int>& ids) {
  detail::expect_rank("embedding", table, 2, "table");
  const Index vocab = table.shape()[0], width = table.shape()[1],
              n = static_cast<Index>(ids.size());
  Tensor y({n, width});
  for (Index i = 0; i < n; ++i) {
    if (ids[i] < 0 || ids[i] >= vocab) {
      detail::shape_error("embedding", "id " + std::to_string(ids[i]) + " outside [0, " +
                                           std::to_string(vocab) + ")");
    }
    y.matrix(n, width).row(i) = table.value().matrix(vocab, width).row(ids[i]);
  }
  const bool rec = should_record({&table});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([table, out, ids, vocab, width, n] {
      if (!out.has_grad()) return;
      MatrixView g = table.grad().matrix(vocab, width);
      const ConstMatrixView gy = std::as_const(out.grad()).matrix(n, width);
      for (Index i = 0; i < n; ++i) g.row(ids[i]) += gy.row(i);
    });
  }
  return out;
}

}  // namespace slv::ops
