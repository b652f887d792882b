// Attention points: spatial softmax (feature map -> points) and the Gaussian
// heatmap (points -> map), on the [0, 1] pixel grid of SARNN.
#include <utility>

#include "autodiff/op_helpers.h"
#include "autodiff/ops.h"

namespace slv::ops {
namespace {

using detail::make_output;
using detail::record_backward;
using detail::should_record;

// Coordinates of pixel index 0..n-1 on [0, 1]; a single pixel sits at 0.
Eigen::ArrayXf unit_grid(Index n) {
  if (n == 1) return Eigen::ArrayXf::Zero(1);
  return Eigen::ArrayXf::LinSpaced(n, 0.0f, 1.0f);
}

}  // namespace

Var spatial_softmax(const Var& x, float temperature) {
  detail::expect_rank("spatial_softmax", x, 4, "input");
  if (!(temperature > 0.0f)) detail::shape_error("spatial_softmax", "temperature must be positive");
  const Shape& s = x.shape();
  const Index rows = s[0] * s[1], height = s[2], width = s[3], pixels = height * width;
  // grid[n] = (x, y) of flat pixel n = (row * width + col).
  RowMatrix grid(pixels, 2);
  const Eigen::ArrayXf gx = unit_grid(width), gy = unit_grid(height);
  for (Index i = 0; i < height; ++i) {
    grid.block(i * width, 0, width, 1) = gx.matrix();
    grid.block(i * width, 1, width, 1).setConstant(gy[i]);
  }
  auto probabilities = std::make_shared<RowMatrix>(x.value().matrix(rows, pixels) / temperature);
  RowMatrix& p = *probabilities;
  const Eigen::VectorXf row_max = p.rowwise().maxCoeff();
  p.colwise() -= row_max;
  // exp of a plain array: Eigen's vectorised exp. On the broadcasting
  // expression it fell back to scalar expf, slow on the many underflows.
  p.array() = p.array().exp();
  p.array().colwise() /= p.rowwise().sum().array();
  Tensor points({s[0], s[1], 2});
  points.matrix(rows, 2).noalias() = p * grid;
  const bool rec = should_record({&x});
  Var out = make_output(std::move(points), rec);
  if (rec) {
    record_backward([x, out, probabilities, grid = std::move(grid), rows, pixels, temperature] {
      if (!out.has_grad()) return;
      const ConstMatrixView g = std::as_const(out.grad()).matrix(rows, 2);
      const ConstMatrixView k = out.value().matrix(rows, 2);
      // d point / d logit_n = p_n (coord_n - point) / T, summed over x and y.
      const Eigen::VectorXf g_dot_k = (g.array() * k.array()).rowwise().sum().matrix();
      RowMatrix d = g * grid.transpose();
      d.colwise() -= g_dot_k;
      x.grad().matrix(rows, pixels).array() += probabilities->array() * d.array() / temperature;
    });
  }
  return out;
}

Var gaussian_heatmap(const Var& points, Index height, Index width, float heatmap_size) {
  detail::expect_rank("gaussian_heatmap", points, 3, "points");
  if (points.shape()[2] != 2) detail::shape_error("gaussian_heatmap", "points must be [B, C, 2]");
  if (height < 1 || width < 1 || !(heatmap_size > 0.0f)) {
    detail::shape_error("gaussian_heatmap", "size and heatmap_size must be positive");
  }
  const Index rows = points.shape()[0] * points.shape()[1];
  const Eigen::ArrayXf gx = unit_grid(width), gy = unit_grid(height);
  // The Gaussian is separable: map[i, j] = ey[i] * ex[j].
  Tensor y({points.shape()[0], points.shape()[1], height, width});
  const ConstMatrixView pts = points.value().matrix(rows, 2);
  for (Index r = 0; r < rows; ++r) {
    const Eigen::ArrayXf ex = (-(gx - pts(r, 0)).square() / heatmap_size).exp();
    const Eigen::ArrayXf ey = (-(gy - pts(r, 1)).square() / heatmap_size).exp();
    MatrixView(y.ptr() + r * height * width, height, width).noalias() =
        ey.matrix() * ex.matrix().transpose();
  }
  const bool rec = should_record({&points});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([points, out, rows, height, width, heatmap_size, gx, gy] {
      if (!out.has_grad()) return;
      const ConstMatrixView pts = points.value().matrix(rows, 2);
      MatrixView gp = points.grad().matrix(rows, 2);
      const Tensor& g = out.grad();
      for (Index r = 0; r < rows; ++r) {
        const Eigen::ArrayXf dx = gx - pts(r, 0), dy = gy - pts(r, 1);
        const Eigen::ArrayXf ex = (-dx.square() / heatmap_size).exp();
        const Eigen::ArrayXf ey = (-dy.square() / heatmap_size).exp();
        const ConstMatrixView gr(g.ptr() + r * height * width, height, width);
        // d map[i,j] / d px = map[i,j] * 2 (x_j - px) / s, likewise for py.
        const Eigen::ArrayXf along_x = (ey.matrix().transpose() * gr).transpose().array();  // [W]
        const Eigen::ArrayXf along_y = (gr * ex.matrix()).array();                          // [H]
        gp(r, 0) += (along_x * ex * 2.0f * dx).sum() / heatmap_size;
        gp(r, 1) += (along_y * ey * 2.0f * dy).sum() / heatmap_size;
      }
    });
  }
  return out;
}

}  // namespace slv::ops
