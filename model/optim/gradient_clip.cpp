#include "optim/gradient_clip.h"

#include <cmath>
#include <stdexcept>

namespace slv {

double clip_gradient_norm(const std::vector<Parameter*>& params, double max_norm) {
  if (!(max_norm >= 0)) throw std::invalid_argument("the gradient norm's bound must be >= 0");
  std::vector<Tensor*> grads;
  double squared = 0;
  for (Parameter* p : params) {
    // has_grad() first: grad() would allocate a zero gradient.
    if (p->frozen() || !p->var().has_grad()) continue;
    Tensor& grad = p->var().grad();
    squared += grad.data.matrix().cast<double>().squaredNorm();
    grads.push_back(&grad);
  }
  const double norm = std::sqrt(squared);
  if (max_norm > 0 && norm > max_norm) {
    const float scale = static_cast<float>(max_norm / norm);
    for (Tensor* grad : grads) grad->data *= scale;
  }
  return norm;
}

}  // namespace slv
