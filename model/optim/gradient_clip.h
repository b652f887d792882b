// Gradient clipping by the global norm (PyTorch's torch.nn.utils.clip_grad_norm_): the
// gradients of all given parameters, taken as one vector, are scaled down to max_norm when that
// vector is longer. The direction is kept, only the step's size is bounded, so one batch whose
// loss jumps (a closed-loop rollout that drifts far) cannot throw the weights far off.
#pragma once

#include <vector>

#include "autodiff/tape.h"

namespace slv {

// Returns the global L2 norm of the gradients before any scaling (the norm, whether clipped or
// not, is what a training log wants). Frozen parameters and those without a gradient are left
// out. max_norm 0 only measures; a negative max_norm throws std::invalid_argument.
double clip_gradient_norm(const std::vector<Parameter*>& params, double max_norm);

}  // namespace slv
