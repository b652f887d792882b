// Layer-norm forward and backward over the rows of a matrix, shared by the
// layer_norm op and the fused LSTM cell.
#pragma once

#include "autodiff/tensor.h"

namespace slv::detail {

// What the backward pass needs from the forward: the normalised input and the
// reciprocal standard deviation of every row.
struct LayerNormCache {
  RowMatrix x_hat;
  Eigen::ArrayXf rstd;
};

// y = x_hat * gamma + beta, x_hat = (x - mean) * rstd, over each row of x.
inline void layer_norm_forward(const RowMatrix& x, const Eigen::ArrayXf& gamma,
                               const Eigen::ArrayXf& beta, float eps, RowMatrix& y,
                               LayerNormCache& cache) {
  const Index d = x.cols();
  const Eigen::ArrayXf mean = x.rowwise().mean().array();
  cache.x_hat = x.colwise() - mean.matrix();
  cache.rstd =
      ((cache.x_hat.array().square().rowwise().sum() / static_cast<float>(d)) + eps).rsqrt();
  cache.x_hat.array().colwise() *= cache.rstd;
  y = ((cache.x_hat.array().rowwise() * gamma.transpose()).rowwise() + beta.transpose()).matrix();
}

// Accumulates gx (when given), ggamma and gbeta (when given) from gy.
inline void layer_norm_backward(const RowMatrix& gy, const Eigen::ArrayXf& gamma,
                                const LayerNormCache& cache, RowMatrix* gx, Eigen::ArrayXf* ggamma,
                                Eigen::ArrayXf* gbeta) {
  if (ggamma) *ggamma += (gy.array() * cache.x_hat.array()).colwise().sum().transpose();
  if (gbeta) *gbeta += gy.array().colwise().sum().transpose();
  if (!gx) return;
  const RowMatrix g_hat = (gy.array().rowwise() * gamma.transpose()).matrix();
  const Eigen::ArrayXf mean_g = g_hat.rowwise().mean().array();
  const Eigen::ArrayXf mean_gx = (g_hat.array() * cache.x_hat.array()).rowwise().mean();
  RowMatrix centred = g_hat.colwise() - mean_g.matrix();
  centred.array() -= cache.x_hat.array().colwise() * mean_gx;
  centred.array().colwise() *= cache.rstd;
  *gx += centred;
}

}  // namespace slv::detail
