// RAdam (Liu et al. 2019, "On the Variance of the Adaptive Learning Rate and
// Beyond"), with the same update as PyTorch's torch.optim.RAdam under
// decoupled_weight_decay=False. Per element, at a parameter's step t (1-based):
//
//   g  = grad + weight_decay * theta
//   m  = beta1 m + (1 - beta1) g            v = beta2 v + (1 - beta2) g^2
//   rho_inf = 2 / (1 - beta2) - 1           rho_t = rho_inf - 2 t beta2^t / (1 - beta2^t)
//   rho_t > 5:  theta -= lr r_t sqrt(1 - beta2^t) / (sqrt(v) + eps) * m / (1 - beta1^t)
//               r_t = sqrt((rho_t - 4)(rho_t - 2) rho_inf / ((rho_inf - 4)(rho_inf - 2) rho_t))
//   otherwise:  theta -= lr m / (1 - beta1^t)      (momentum SGD while the variance is intractable)
//
// The paper's Algorithm 2 switches at rho_t > 4 and has no eps; PyTorch (and the
// authors' code) switch at rho_t > 5 and add eps to sqrt(v) before the
// sqrt(1 - beta2^t) correction. We follow PyTorch, so checkpoints and
// hyperparameters carry over. With beta2 = 0.999 the first rectified step is t = 6.
#pragma once

#include <cstdint>
#include <vector>

#include "autodiff/tape.h"
#include "autodiff/tensor.h"

namespace slv {

// Doubles, like PyTorch's Python floats: 1 - 0.999f is not 0.001, and the
// difference would show in rho_t and in v.
struct RAdamOptions {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;  // L2 penalty added to the gradient (not decoupled)
};

class RAdam {
 public:
  // Per-parameter state, as PyTorch keeps it: the parameter's own step count
  // and the two moment estimates (same shape as the parameter).
  struct State {
    int64_t step = 0;
    Tensor m, v;
  };

  // The parameters must outlive the optimiser; null or repeated entries throw,
  // as do out-of-range options.
  explicit RAdam(std::vector<Parameter*> params, RAdamOptions options = {});

  // Updates every parameter that is not frozen and holds a gradient. As in
  // PyTorch (which skips params whose grad is None), a skipped parameter's
  // state, including its step count, does not advance.
  void step();
  // Drops all gradients (PyTorch's zero_grad(set_to_none=True)).
  void zero_grad();

  // Calls to step() since construction or the last set_steps().
  int64_t steps() const { return steps_; }
  void set_steps(int64_t steps);

  const RAdamOptions& options() const { return options_; }
  void set_lr(double lr);  // for schedules
  // Parameter i steps with lr * scale (PyTorch's per-group learning rates); 1 by default.
  void set_lr_scale(size_t i, double scale);

  // Checkpoint access, indexed like the constructor's parameter list.
  const std::vector<Parameter*>& params() const { return params_; }
  const State& state(size_t i) const { return states_.at(i); }
  // Throws unless m and v have the parameter's shape and step >= 0.
  void set_state(size_t i, State state);

 private:
  std::vector<Parameter*> params_;
  std::vector<State> states_;
  std::vector<double> lr_scales_;
  RAdamOptions options_;
  int64_t steps_ = 0;
};

}  // namespace slv
