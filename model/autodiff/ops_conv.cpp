// conv2d and conv_transpose2d (NCHW, stride 1, no padding) as im2col + GEMM.
//
// Two directions occur, each one GEMM per image:
//   gather  (conv2d forward; both ops' weight gradient; conv_transpose2d's
//           input gradient): W[Cout, Cin*k*k] * im2col(x), where im2col turns
//           x [C, H, W] into cols [C*k*k, Ho*Wo], cols[(c,a,b), (i,j)] = x[c, i+a, j+b];
//   scatter (conv2d's input gradient; conv_transpose2d's forward): the adjoint,
//           dst[b, y, x] += sum_a,i,j src[a, y-i, x-j] w[a, b, i, j].
// The scatter has two GEMM forms with the same FLOPs: col2im(W^T * src), whose
// GEMM has inner dimension A (the source channels), or the "full" convolution
// flip(W) * im2col(src padded by k-1), inner dimension A*k*k and B output rows.
// Eigen's GEMM is slow when either the output rows or the inner dimension are
// a handful (measured: 31 vs 115 GFLOP/s), so ScatterConv picks col2im when
// the source has more channels than the destination, the full form otherwise.
// Working per image keeps the column buffer in cache; images run in parallel
// over the OpenMP threads, each GEMM on one thread. Where the output rows are at
// least one vector wide, the gather and (for kernels up to 5 x 5) both weight
// gradients run in the direct kernels of conv_direct.h instead, without im2col.
#include <omp.h>

#include <algorithm>
#include <optional>
#include <utility>

#include "autodiff/conv_direct.h"
#include "autodiff/op_helpers.h"
#include "autodiff/ops.h"

namespace slv::ops {
namespace {

using detail::accumulate_weight_gradient;
using detail::DirectConv;
using detail::make_output;
using detail::record_backward;
using detail::should_record;
using detail::weight_gradient_applies;

// A k x k window sliding over a [channels, height, width] image padded by `pad`.
struct Window {
  Index channels, height, width, kernel, pad;
  Index out_height() const { return height + 2 * pad - kernel + 1; }
  Index out_width() const { return width + 2 * pad - kernel + 1; }
  Index image_size() const { return channels * height * width; }
  Index col_rows() const { return channels * kernel * kernel; }
  Index col_cols() const { return out_height() * out_width(); }
};

void im2col(const float* image, const Window& w, RowMatrix& cols) {
  const Index oh = w.out_height(), ow = w.out_width();
  cols.resize(w.col_rows(), w.col_cols());
  for (Index c = 0; c < w.channels; ++c) {
    for (Index a = 0; a < w.kernel; ++a) {
      for (Index b = 0; b < w.kernel; ++b) {
        float* row = cols.row((c * w.kernel + a) * w.kernel + b).data();
        // Output columns j whose source column j + b - pad lies inside the image.
        const Index j0 = std::clamp<Index>(w.pad - b, 0, ow);
        const Index j1 = std::clamp<Index>(w.width + w.pad - b, j0, ow);
        for (Index i = 0; i < oh; ++i) {
          float* dst = row + i * ow;
          const Index y = i + a - w.pad;
          if (y < 0 || y >= w.height) {
            std::fill(dst, dst + ow, 0.0f);
            continue;
          }
          const float* src = image + (c * w.height + y) * w.width + (b - w.pad);
          std::fill(dst, dst + j0, 0.0f);
          std::copy(src + j0, src + j1, dst + j0);
          std::fill(dst + j1, dst + ow, 0.0f);
        }
      }
    }
  }
}

// image += col2im(cols) for a valid window (pad 0): the adjoint of im2col.
void col2im_add(const RowMatrix& cols, const Window& w, float* image) {
  const Index oh = w.out_height(), ow = w.out_width();
  for (Index c = 0; c < w.channels; ++c) {
    for (Index a = 0; a < w.kernel; ++a) {
      for (Index b = 0; b < w.kernel; ++b) {
        const float* row = cols.row((c * w.kernel + a) * w.kernel + b).data();
        for (Index i = 0; i < oh; ++i) {
          Eigen::Map<Eigen::ArrayXf>(image + (c * w.height + i + a) * w.width + b, ow) +=
              Eigen::Map<const Eigen::ArrayXf>(row + i * ow, ow);
        }
      }
    }
  }
}

// w [A, B, k, k] -> [B, A*k*k] with entry (b, (a, i, j)) = w[a, b, k-1-i, k-1-j]:
// the kernel of the full convolution that is the adjoint of a valid one.
RowMatrix flipped_kernel(const Tensor& w) {
  const Index na = w.shape[0], nb = w.shape[1], k = w.shape[2], kk = k * k;
  RowMatrix out(nb, na * kk);
  for (Index a = 0; a < na; ++a) {
    for (Index b = 0; b < nb; ++b) {
      const float* src = w.ptr() + (a * nb + b) * kk;
      for (Index t = 0; t < kk; ++t) out(b, a * kk + t) = src[kk - 1 - t];
    }
  }
  return out;
}

// Column buffers owned by one thread, reused from image to image so that the
// large allocations happen once per thread.
struct Scratch {
  RowMatrix cols, more_cols;
};

// dst [B, h+k-1, w+k-1] += scatter of src [A, h, w] through w [A, B, k, k],
// in whichever GEMM form suits the channel counts (see the top of the file).
class ScatterConv {
 public:
  ScatterConv(const Tensor& weight, Index src_height, Index src_width)
      : a_(weight.shape[0]),
        b_(weight.shape[1]),
        k_(weight.shape[2]),
        h_(src_height),
        w_(src_width),
        use_col2im_(a_ > b_) {
    if (use_col2im_) {
      transposed_ = weight.matrix(a_, b_ * k_ * k_).transpose();
    } else {
      flipped_ = flipped_kernel(weight);
      if (DirectConv::applies(w_ + k_ - 1)) direct_.emplace(flipped_.data(), b_, a_, k_);
    }
  }

  void apply(const float* src, float* dst, Scratch& s) const {
    const Window dst_window{b_, h_ + k_ - 1, w_ + k_ - 1, k_, 0};
    if (use_col2im_) {
      s.more_cols.noalias() = transposed_ * ConstMatrixView(src, a_, h_ * w_);
      col2im_add(s.more_cols, dst_window, dst);
    } else if (direct_) {
      // The full convolution as a valid one over src padded by k - 1.
      const Index ph = h_ + 2 * (k_ - 1), pw = w_ + 2 * (k_ - 1);
      s.more_cols.setZero(a_, ph * pw);
      for (Index c = 0; c < a_; ++c)
        for (Index i = 0; i < h_; ++i)
          std::copy(src + (c * h_ + i) * w_, src + (c * h_ + i + 1) * w_,
                    s.more_cols.data() + (c * ph + i + k_ - 1) * pw + k_ - 1);
      direct_->apply(s.more_cols.data(), ph, pw, dst, true);
    } else {
      im2col(src, Window{a_, h_, w_, k_, k_ - 1}, s.more_cols);
      MatrixView(dst, b_, dst_window.height * dst_window.width).noalias() += flipped_ * s.more_cols;
    }
  }

 private:
  Index a_, b_, k_, h_, w_;
  bool use_col2im_;
  RowMatrix transposed_, flipped_;
  std::optional<DirectConv> direct_;  // the full form, for rows wide enough
};

// Runs body(image, weight_gradient_part, scratch) for every image of the
// batch in parallel. With `total`, each thread sums its weight gradient into
// its own accumulator, reduced into `total` at the end.
template <typename Body>
void for_each_image(Index batch, Index acc_rows, Index acc_cols, RowMatrix* total, Body body) {
  const int threads = static_cast<int>(std::min<Index>(num_threads(), std::max<Index>(batch, 1)));
  std::vector<RowMatrix> partial(total ? threads : 0, RowMatrix::Zero(acc_rows, acc_cols));
  std::vector<Scratch> scratch(threads);
  if (threads == 1) {
    // No parallel region: inside even a one-thread region, Eigen's GEMM would
    // open a nested one, and nested teams are created afresh every time
    // (measured: a batch-of-one step took 2.4x longer on 2 threads than on 1).
    // Outside it, the GEMMs use the thread pool themselves.
    for (Index b = 0; b < batch; ++b) body(b, total ? &partial[0] : nullptr, scratch[0]);
  } else {
#pragma omp parallel for num_threads(threads) schedule(static)
    for (Index b = 0; b < batch; ++b) {
      const int thread = omp_get_thread_num();
      body(b, total ? &partial[thread] : nullptr, scratch[thread]);
    }
  }
  if (total) {
    for (const RowMatrix& p : partial) *total += p;
  }
}

// Sum of an NCHW tensor over batch and pixels, per channel: the bias gradient.
Eigen::ArrayXf channel_sums(const Tensor& t, Index batch, Index channels) {
  const Index pixels = t.numel() / (batch * channels);
  const Eigen::VectorXf per_plane = t.matrix(batch * channels, pixels).rowwise().sum();
  return Eigen::Map<const RowMatrix>(per_plane.data(), batch, channels)
      .colwise()
      .sum()
      .transpose()
      .array();
}

void check_conv_inputs(const char* op, const Var& x, const Var& weight, const Var& bias,
                       Index weight_in, Index out_channels) {
  detail::expect_rank(op, x, 4, "input");
  detail::expect_rank(op, weight, 4, "weight");
  const Shape& w = weight.shape();
  if (w[2] != w[3]) detail::shape_error(op, "kernel must be square, got " + to_string(w));
  if (x.shape()[1] != weight_in) {
    detail::shape_error(op,
                        "input " + to_string(x.shape()) + " does not match weight " + to_string(w));
  }
  if (bias.defined()) detail::expect_shape(op, bias, {out_channels}, "bias");
}

}  // namespace

Var conv2d(const Var& x, const Var& weight, const Var& bias) {
  detail::expect_rank("conv2d", weight, 4, "weight");
  const Shape& ws = weight.shape();
  const Index cout = ws[0], k = ws[2];
  check_conv_inputs("conv2d", x, weight, bias, ws[1], cout);
  const Shape& xs = x.shape();
  if (xs[2] < k || xs[3] < k)
    detail::shape_error("conv2d", "input " + to_string(xs) + " smaller than kernel");
  const Window valid{xs[1], xs[2], xs[3], k, 0};
  const Index oh = valid.out_height(), ow = valid.out_width(), out_image = cout * oh * ow;
  // Not zero-filled: every value is written below (the direct kernel does not accumulate here).
  Tensor y({xs[0], cout, oh, ow}, Eigen::ArrayXf(xs[0] * cout * oh * ow));
  const ConstMatrixView wm = weight.value().matrix(cout, valid.col_rows());
  const std::optional<DirectConv> direct =
      DirectConv::applies(ow) ? std::make_optional<DirectConv>(weight.value().ptr(), cout, xs[1], k)
                              : std::nullopt;
  for_each_image(xs[0], 0, 0, nullptr, [&](Index b, RowMatrix*, Scratch& s) {
    const float* xb = x.value().ptr() + b * valid.image_size();
    MatrixView yb(y.ptr() + b * out_image, cout, oh * ow);
    if (direct) {
      direct->apply(xb, xs[2], xs[3], yb.data(), false);
    } else {
      im2col(xb, valid, s.cols);
      yb.noalias() = wm * s.cols;
    }
    if (bias.defined()) yb.colwise() += bias.value().data.matrix();
  });
  const bool rec = should_record({&x, &weight, &bias});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([x, weight, bias, out, valid, cout, oh, ow, out_image] {
      if (!out.has_grad()) return;
      const Tensor& gy = out.grad();
      const Index batch = x.shape()[0];
      const bool need_w = weight.requires_grad(), need_x = x.requires_grad();
      RowMatrix gw = RowMatrix::Zero(cout, valid.col_rows());
      // The input gradient scatters gy back through the kernel.
      const std::optional<ScatterConv> scatter =
          need_x ? std::make_optional<ScatterConv>(weight.value(), oh, ow) : std::nullopt;
      float* gx = need_x ? x.grad().ptr() : nullptr;
      for_each_image(batch, cout, valid.col_rows(), need_w ? &gw : nullptr,
                     [&](Index b, RowMatrix* gw_part, Scratch& s) {
                       const float* gyb = gy.ptr() + b * out_image;
                       const float* xb = x.value().ptr() + b * valid.image_size();
                       if (gw_part && weight_gradient_applies(ow, valid.kernel)) {
                         accumulate_weight_gradient(gyb, xb, cout, valid.channels, valid.height,
                                                    valid.width, valid.kernel, gw_part->data());
                       } else if (gw_part) {
                         im2col(xb, valid, s.cols);
                         gw_part->noalias() +=
                             ConstMatrixView(gyb, cout, oh * ow) * s.cols.transpose();
                       }
                       if (gx) scatter->apply(gyb, gx + b * valid.image_size(), s);
                     });
      if (need_w) weight.grad().matrix(cout, valid.col_rows()) += gw;
      if (bias.requires_grad()) bias.grad().data += channel_sums(gy, batch, cout);
    });
  }
  return out;
}

Var conv_transpose2d(const Var& x, const Var& weight, const Var& bias) {
  detail::expect_rank("conv_transpose2d", weight, 4, "weight");
  const Shape& ws = weight.shape();
  const Index cin = ws[0], cout = ws[1], k = ws[2];
  check_conv_inputs("conv_transpose2d", x, weight, bias, cin, cout);
  const Shape& xs = x.shape();
  // The forward scatters x through the kernel.
  const Index oh = xs[2] + k - 1, ow = xs[3] + k - 1, out_image = cout * oh * ow,
              in_image = cin * xs[2] * xs[3];
  Tensor y({xs[0], cout, oh, ow});
  const ScatterConv scatter(weight.value(), xs[2], xs[3]);
  for_each_image(xs[0], 0, 0, nullptr, [&](Index b, RowMatrix*, Scratch& s) {
    float* yb = y.ptr() + b * out_image;
    scatter.apply(x.value().ptr() + b * in_image, yb, s);
    if (bias.defined()) MatrixView(yb, cout, oh * ow).colwise() += bias.value().data.matrix();
  });
  const bool rec = should_record({&x, &weight, &bias});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([x, weight, bias, out, cin, cout, k, oh, ow, out_image] {
      if (!out.has_grad()) return;
      const Tensor& gy = out.grad();
      const Index batch = x.shape()[0], pixels = x.shape()[2] * x.shape()[3];
      // Both gradients gather gy through a valid window, back to x's size.
      const Window valid{cout, oh, ow, k, 0};
      const ConstMatrixView wm = weight.value().matrix(cin, valid.col_rows());
      const bool need_w = weight.requires_grad();
      RowMatrix gw = RowMatrix::Zero(cin, valid.col_rows());
      float* gx = x.requires_grad() ? x.grad().ptr() : nullptr;
      const std::optional<DirectConv> direct =
          gx && DirectConv::applies(x.shape()[3])
              ? std::make_optional<DirectConv>(weight.value().ptr(), cin, cout, k)
              : std::nullopt;
      for_each_image(batch, cin, valid.col_rows(), need_w ? &gw : nullptr,
                     [&](Index b, RowMatrix* gw_part, Scratch& s) {
                       const float* gyb = gy.ptr() + b * out_image;
                       const float* xb = x.value().ptr() + b * cin * pixels;
                       const bool direct_w = gw_part && weight_gradient_applies(x.shape()[3], k);
                       if ((gw_part && !direct_w) || (gx && !direct)) im2col(gyb, valid, s.cols);
                       if (direct_w) {
                         accumulate_weight_gradient(xb, gyb, cin, cout, oh, ow, k, gw_part->data());
                       } else if (gw_part) {
                         gw_part->noalias() +=
                             ConstMatrixView(xb, cin, pixels) * s.cols.transpose();
                       }
                       if (direct) {
                         direct->apply(gyb, oh, ow, gx + b * cin * pixels, true);
                       } else if (gx) {
                         MatrixView(gx + b * cin * pixels, cin, pixels).noalias() += wm * s.cols;
                       }
                     });
      if (need_w) weight.grad().matrix(cin, valid.col_rows()) += gw;
      if (bias.requires_grad()) bias.grad().data += channel_sums(gy, batch, cout);
    });
  }
  return out;
}

}  // namespace slv::ops
