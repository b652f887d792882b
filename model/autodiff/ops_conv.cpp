// conv2d and conv_transpose2d (NCHW, stride 1, no padding) as im2col + GEMM.
//
// Both ops are built from the same two pieces on one image at a time:
//   im2col: x [C, H, W] -> cols [C*k*k, Ho*Wo], cols[(c,a,b), (i,j)] = x[c, i+a, j+b]
//   col2im: the adjoint, scatter-adding cols back into an image.
// conv2d is W[Cout, Cin*k*k] * im2col(x); conv_transpose2d is
// col2im(W[Cin, Cout*k*k]^T * x), i.e. conv2d's input-gradient pass. Working
// per image keeps the column buffer in cache; images run in parallel over the
// OpenMP threads, each GEMM on one thread.
#include <omp.h>

#include <utility>

#include "autodiff/op_helpers.h"
#include "autodiff/ops.h"

namespace slv::ops {
namespace {

using detail::make_output;
using detail::record_backward;
using detail::should_record;

struct ConvGeometry {
  Index batch, channels, height, width, kernel, out_height, out_width;
  Index image_size() const { return channels * height * width; }
  Index col_rows() const { return channels * kernel * kernel; }
  Index col_cols() const { return out_height * out_width; }
};

// cols = im2col(image): each (channel, ki, kj) row copies out_height runs of
// out_width contiguous pixels.
void im2col(const float* image, const ConvGeometry& g, RowMatrix& cols) {
  cols.resize(g.col_rows(), g.col_cols());
  for (Index c = 0; c < g.channels; ++c) {
    for (Index a = 0; a < g.kernel; ++a) {
      for (Index b = 0; b < g.kernel; ++b) {
        float* row = cols.row((c * g.kernel + a) * g.kernel + b).data();
        const float* src = image + (c * g.height + a) * g.width + b;
        for (Index i = 0; i < g.out_height; ++i) {
          std::copy(src + i * g.width, src + i * g.width + g.out_width, row + i * g.out_width);
        }
      }
    }
  }
}

// image += col2im(cols), the adjoint of im2col.
void col2im_add(const RowMatrix& cols, const ConvGeometry& g, float* image) {
  for (Index c = 0; c < g.channels; ++c) {
    for (Index a = 0; a < g.kernel; ++a) {
      for (Index b = 0; b < g.kernel; ++b) {
        const float* row = cols.row((c * g.kernel + a) * g.kernel + b).data();
        float* dst = image + (c * g.height + a) * g.width + b;
        for (Index i = 0; i < g.out_height; ++i) {
          Eigen::Map<Eigen::ArrayXf>(dst + i * g.width, g.out_width) +=
              Eigen::Map<const Eigen::ArrayXf>(row + i * g.out_width, g.out_width);
        }
      }
    }
  }
}

// Runs body(image, weight_gradient_part, scratch) for every image of the
// batch in parallel. Each thread owns a scratch column buffer, reused from
// image to image so that the large allocation happens once per thread, and
// (when `total` is given) its own weight-gradient accumulator, reduced into
// `total` at the end.
template <typename Body>
void for_each_image(Index batch, Index acc_rows, Index acc_cols, RowMatrix* total, Body body) {
  const int threads = static_cast<int>(std::min<Index>(num_threads(), std::max<Index>(batch, 1)));
  std::vector<RowMatrix> partial(total ? threads : 0, RowMatrix::Zero(acc_rows, acc_cols));
  std::vector<RowMatrix> scratch(threads);
#pragma omp parallel for num_threads(threads) schedule(static)
  for (Index b = 0; b < batch; ++b) {
    const int thread = omp_get_thread_num();
    body(b, total ? &partial[thread] : nullptr, scratch[thread]);
  }
  if (total) {
    for (const RowMatrix& p : partial) *total += p;
  }
}

// Sum of an NCHW tensor over batch and pixels, per channel: the bias gradient.
Eigen::ArrayXf channel_sums(const Tensor& t, Index batch, Index channels) {
  const Index pixels = t.numel() / (batch * channels);
  const Eigen::VectorXf per_plane = t.matrix(batch * channels, pixels).rowwise().sum();
  return Eigen::Map<const RowMatrix>(per_plane.data(), batch, channels).colwise().sum().transpose().array();
}

void check_conv_inputs(const char* op, const Var& x, const Var& weight, const Var& bias, Index weight_in,
                       Index out_channels) {
  detail::expect_rank(op, x, 4, "input");
  detail::expect_rank(op, weight, 4, "weight");
  const Shape& w = weight.shape();
  if (w[2] != w[3]) detail::shape_error(op, "kernel must be square, got " + to_string(w));
  if (x.shape()[1] != weight_in) {
    detail::shape_error(op, "input " + to_string(x.shape()) + " does not match weight " + to_string(w));
  }
  if (bias.defined()) detail::expect_shape(op, bias, {out_channels}, "bias");
}

}  // namespace

Var conv2d(const Var& x, const Var& weight, const Var& bias) {
  const Shape& ws = weight.shape();
  if (weight.value().rank() != 4) detail::shape_error("conv2d", "weight must have rank 4");
  const Index cout = ws[0], k = ws[2];
  check_conv_inputs("conv2d", x, weight, bias, ws[1], cout);
  const Shape& xs = x.shape();
  if (xs[2] < k || xs[3] < k) detail::shape_error("conv2d", "input " + to_string(xs) + " smaller than kernel");
  const ConvGeometry g{xs[0], xs[1], xs[2], xs[3], k, xs[2] - k + 1, xs[3] - k + 1};
  Tensor y({g.batch, cout, g.out_height, g.out_width});
  const ConstMatrixView wm = weight.value().matrix(cout, g.col_rows());
  const Index out_image = cout * g.col_cols();
  for_each_image(g.batch, 0, 0, nullptr, [&](Index b, RowMatrix*, RowMatrix& cols) {
    im2col(x.value().ptr() + b * g.image_size(), g, cols);
    MatrixView yb(y.ptr() + b * out_image, cout, g.col_cols());
    yb.noalias() = wm * cols;
    if (bias.defined()) yb.colwise() += bias.value().data.matrix();
  });
  const bool rec = should_record({&x, &weight, &bias});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([x, weight, bias, out, g, cout, out_image] {
      if (!out.has_grad()) return;
      const Tensor& gy = out.grad();
      const ConstMatrixView wm = weight.value().matrix(cout, g.col_rows());
      RowMatrix gw = RowMatrix::Zero(cout, g.col_rows());
      const bool need_w = weight.requires_grad(), need_x = x.requires_grad();
      float* gx = need_x ? x.grad().ptr() : nullptr;
      for_each_image(g.batch, cout, g.col_rows(), need_w ? &gw : nullptr, [&](Index b, RowMatrix* gw_part, RowMatrix& cols) {
        const ConstMatrixView gyb(gy.ptr() + b * out_image, cout, g.col_cols());
        if (gw_part) {
          im2col(x.value().ptr() + b * g.image_size(), g, cols);
          gw_part->noalias() += gyb * cols.transpose();
        }
        if (gx) {
          cols.noalias() = wm.transpose() * gyb;
          col2im_add(cols, g, gx + b * g.image_size());
        }
      });
      if (need_w) weight.grad().matrix(cout, g.col_rows()) += gw;
      if (bias.requires_grad()) bias.grad().data += channel_sums(gy, g.batch, cout);
    });
  }
  return out;
}

Var conv_transpose2d(const Var& x, const Var& weight, const Var& bias) {
  const Shape& ws = weight.shape();
  if (weight.value().rank() != 4) detail::shape_error("conv_transpose2d", "weight must have rank 4");
  const Index cin = ws[0], cout = ws[1], k = ws[2];
  check_conv_inputs("conv_transpose2d", x, weight, bias, cin, cout);
  const Shape& xs = x.shape();
  // Geometry of the equivalent conv2d whose input is this op's output.
  const ConvGeometry g{xs[0], cout, xs[2] + k - 1, xs[3] + k - 1, k, xs[2], xs[3]};
  const Index in_image = cin * g.col_cols();
  Tensor y({g.batch, cout, g.height, g.width});
  const ConstMatrixView wm = weight.value().matrix(cin, g.col_rows());
  for_each_image(g.batch, 0, 0, nullptr, [&](Index b, RowMatrix*, RowMatrix& cols) {
    const ConstMatrixView xb(x.value().ptr() + b * in_image, cin, g.col_cols());
    cols.noalias() = wm.transpose() * xb;
    float* yb = y.ptr() + b * g.image_size();
    col2im_add(cols, g, yb);
    if (bias.defined()) {
      MatrixView(yb, cout, g.height * g.width).colwise() += bias.value().data.matrix();
    }
  });
  const bool rec = should_record({&x, &weight, &bias});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([x, weight, bias, out, g, cin, in_image] {
      if (!out.has_grad()) return;
      const Tensor& gy = out.grad();
      const ConstMatrixView wm = weight.value().matrix(cin, g.col_rows());
      RowMatrix gw = RowMatrix::Zero(cin, g.col_rows());
      const bool need_w = weight.requires_grad();
      float* gx = x.requires_grad() ? x.grad().ptr() : nullptr;
      for_each_image(g.batch, cin, g.col_rows(), need_w ? &gw : nullptr, [&](Index b, RowMatrix* gw_part, RowMatrix& cols) {
        im2col(gy.ptr() + b * g.image_size(), g, cols);
        if (gw_part) {
          const ConstMatrixView xb(x.value().ptr() + b * in_image, cin, g.col_cols());
          gw_part->noalias() += xb * cols.transpose();
        }
        if (gx) MatrixView(gx + b * in_image, cin, g.col_cols()).noalias() += wm * cols;
      });
      if (need_w) weight.grad().matrix(cin, g.col_rows()) += gw;
      if (bias.requires_grad()) bias.grad().data += channel_sums(gy, g.batch, g.channels);
    });
  }
  return out;
}

}  // namespace slv::ops
