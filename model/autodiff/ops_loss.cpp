// Losses: (masked) mean squared error and token cross-entropy with padding.
#include <cmath>
#include <utility>

#include "autodiff/op_helpers.h"
#include "autodiff/ops.h"

namespace slv::ops {

using detail::make_output;
using detail::record_backward;
using detail::should_record;

Var mse(const Var& pred, const Var& target, const Tensor* mask) {
  detail::expect_shape("mse", target, pred.shape(), "target");
  if (mask && mask->shape != pred.shape()) {
    detail::shape_error(
        "mse", "mask shape " + to_string(mask->shape) + " differs from " + to_string(pred.shape()));
  }
  const Eigen::ArrayXf diff = pred.value().data - target.value().data;
  double weight_sum = 0.0, loss_sum = 0.0;
  if (mask) {
    weight_sum = mask->data.cast<double>().sum();
    loss_sum = (mask->data * diff.square()).cast<double>().sum();
  } else {
    weight_sum = static_cast<double>(diff.size());
    loss_sum = diff.square().cast<double>().sum();
  }
  Tensor y(Shape{});
  // An empty selection contributes nothing rather than NaN.
  const float inv_weight = weight_sum > 0.0 ? static_cast<float>(1.0 / weight_sum) : 0.0f;
  y.data[0] = static_cast<float>(loss_sum) * inv_weight;
  const bool rec = should_record({&pred, &target});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    std::shared_ptr<const Tensor> mask_copy =
        mask ? std::make_shared<const Tensor>(*mask) : nullptr;
    record_backward([pred, target, out, mask_copy, inv_weight] {
      if (!out.has_grad()) return;
      Eigen::ArrayXf g =
          (pred.value().data - target.value().data) * (2.0f * inv_weight * out.grad().data[0]);
      if (mask_copy) g *= mask_copy->data;
      if (pred.requires_grad()) pred.accumulate_grad(g);
      if (target.requires_grad()) target.grad().data -= g;
    });
  }
  return out;
}

Var cross_entropy(const Var& logits, const std::vector<int>& targets, float cap) {
  if (logits.value().rank() < 1) detail::shape_error("cross_entropy", "logits need a class axis");
  const Index vocab = logits.value().dim(-1),
              rows = logits.value().numel() / std::max<Index>(vocab, 1);
  if (static_cast<Index>(targets.size()) != rows) {
    detail::shape_error("cross_entropy", std::to_string(targets.size()) + " targets for " +
                                             std::to_string(rows) + " rows of logits");
  }
  const ConstMatrixView x = logits.value().matrix(rows, vocab);
  // Softmax probabilities of the counted rows, kept for the backward pass.
  auto probabilities = std::make_shared<RowMatrix>(RowMatrix::Zero(rows, vocab));
  double loss_sum = 0.0;
  Index counted = 0;
  std::vector<bool> capped(size_t(rows), false);
  for (Index r = 0; r < rows; ++r) {
    const int t = targets[r];
    if (t < 0) continue;
    if (t >= vocab) {
      detail::shape_error("cross_entropy", "target " + std::to_string(t) +
                                               " outside vocabulary of " + std::to_string(vocab));
    }
    const float row_max = x.row(r).maxCoeff();
    const Eigen::ArrayXf e = (x.row(r).array() - row_max).exp().transpose();
    const float total = e.sum();
    const double row_loss = std::log(static_cast<double>(total)) + row_max - x(r, t);
    ++counted;
    if (row_loss > cap) {  // counted at the cap, with no gradient: its probabilities stay 0
      loss_sum += cap;
      capped[r] = true;
      continue;
    }
    probabilities->row(r) = (e / total).matrix().transpose();
    loss_sum += row_loss;
  }
  Tensor y(Shape{});
  const float inv_count = counted > 0 ? 1.0f / static_cast<float>(counted) : 0.0f;
  y.data[0] = static_cast<float>(loss_sum) * inv_count;
  const bool rec = should_record({&logits});
  Var out = make_output(std::move(y), rec);
  if (rec) {
    record_backward([logits, out, probabilities, targets, capped, rows, vocab, inv_count] {
      if (!out.has_grad()) return;
      // d/dlogits = (softmax - onehot) / count on the counted rows.
      RowMatrix g = *probabilities;
      for (Index r = 0; r < rows; ++r) {
        if (targets[r] >= 0 && !capped[size_t(r)]) g(r, targets[r]) -= 1.0f;
      }
      logits.grad().matrix(rows, vocab) += g * (inv_count * out.grad().data[0]);
    });
  }
  return out;
}

}  // namespace slv::ops
