#include "optim/radam.h"

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>

namespace slv {

namespace {

void check_options(const RAdamOptions& o) {
  // The same ranges PyTorch accepts.
  if (!(o.lr >= 0.0)) throw std::invalid_argument("RAdam: lr must be >= 0");
  if (!(o.eps >= 0.0)) throw std::invalid_argument("RAdam: eps must be >= 0");
  if (!(o.beta1 >= 0.0 && o.beta1 < 1.0)) throw std::invalid_argument("RAdam: beta1 not in [0, 1)");
  if (!(o.beta2 >= 0.0 && o.beta2 < 1.0)) throw std::invalid_argument("RAdam: beta2 not in [0, 1)");
  if (!(o.weight_decay >= 0.0)) throw std::invalid_argument("RAdam: weight_decay must be >= 0");
}

// Moment updates for one parameter; `g` is an Eigen expression (the gradient,
// possibly plus weight decay), evaluated in both lines rather than stored.
template <typename Grad>
void update_moments(RAdam::State& s, const Grad& g, float beta1, float one_minus_beta1, float beta2,
                    float one_minus_beta2) {
  s.m.data = beta1 * s.m.data + one_minus_beta1 * g;
  s.v.data = beta2 * s.v.data + one_minus_beta2 * g.square();
}

// Eigen's vectorised sqrt (EIGEN_FAST_MATH, on by default with AVX) is an
// rsqrt estimate plus one Newton step that flushes denormal inputs to zero:
// with eps = 0 a tiny but nonzero v would then divide by zero. std::sqrt is
// correctly rounded, like PyTorch's.
float exact_sqrt(float x) {
  return std::sqrt(x);
}

}  // namespace

RAdam::RAdam(std::vector<Parameter*> params, RAdamOptions options)
    : params_(std::move(params)), options_(options) {
  check_options(options_);
  std::set<const Parameter*> seen;
  for (const Parameter* p : params_) {
    if (p == nullptr) throw std::invalid_argument("RAdam: null parameter");
    // A repeated parameter would be stepped twice per step().
    if (!seen.insert(p).second)
      throw std::invalid_argument("RAdam: repeated parameter " + p->name());
    const Shape& shape = p->value().shape;
    states_.push_back(State{0, Tensor(shape), Tensor(shape)});
    lr_scales_.push_back(1.0);
  }
}

void RAdam::step() {
  const double beta1 = options_.beta1, beta2 = options_.beta2;
  const double rho_inf = 2.0 / (1.0 - beta2) - 1.0;
  // Element math runs in float; the scalars are rounded once, from double.
  const float b1 = static_cast<float>(beta1), b2 = static_cast<float>(beta2);
  const float one_minus_b1 = static_cast<float>(1.0 - beta1);
  const float one_minus_b2 = static_cast<float>(1.0 - beta2);
  const float eps = static_cast<float>(options_.eps);
  const float wd = static_cast<float>(options_.weight_decay);

  for (size_t i = 0; i < params_.size(); ++i) {
    Parameter& p = *params_[i];
    // has_grad() first: grad() would allocate a zero gradient.
    if (p.frozen() || !p.var().has_grad()) continue;
    Eigen::ArrayXf& theta = p.value().data;
    const Tensor& grad = p.var().grad();
    State& s = states_[i];
    if (grad.shape != p.value().shape || s.m.shape != p.value().shape) {
      throw std::logic_error("RAdam: parameter " + p.name() + " " + to_string(p.value().shape) +
                             " has gradient " + to_string(grad.shape) + " and state " +
                             to_string(s.m.shape));
    }

    // Weight decay goes into the moments but never into the stored gradient.
    if (wd != 0.0f) {
      update_moments(s, grad.data + wd * theta, b1, one_minus_b1, b2, one_minus_b2);
    } else {
      update_moments(s, grad.data, b1, one_minus_b1, b2, one_minus_b2);
    }

    const double lr = options_.lr * lr_scales_[i];
    const int64_t t = ++s.step;
    const double td = static_cast<double>(t);
    const double bias1 = 1.0 - std::pow(beta1, td);
    const double bias2 = 1.0 - std::pow(beta2, td);
    const double rho_t = rho_inf - 2.0 * td * std::pow(beta2, td) / bias2;
    if (rho_t > 5.0) {
      const double r = std::sqrt((rho_t - 4.0) * (rho_t - 2.0) * rho_inf /
                                 ((rho_inf - 4.0) * (rho_inf - 2.0) * rho_t));
      // lr * r * l * m_hat with l = sqrt(bias2) / (sqrt(v) + eps): eps is added
      // to the uncorrected sqrt(v), as in PyTorch.
      const float step_size = static_cast<float>(lr * r * std::sqrt(bias2) / bias1);
      theta -= step_size * s.m.data / (s.v.data.unaryExpr(&exact_sqrt) + eps);
    } else {
      theta -= static_cast<float>(lr / bias1) * s.m.data;
    }
  }
  ++steps_;
}

void RAdam::zero_grad() {
  for (Parameter* p : params_) p->var().zero_grad();
}

void RAdam::set_steps(int64_t steps) {
  if (steps < 0) throw std::invalid_argument("RAdam: negative step count");
  steps_ = steps;
}

void RAdam::set_lr_scale(size_t i, double scale) {
  if (!(scale > 0.0)) throw std::invalid_argument("RAdam: learning-rate scale must be positive");
  lr_scales_.at(i) = scale;
}

void RAdam::set_lr(double lr) {
  RAdamOptions next = options_;
  next.lr = lr;
  check_options(next);
  options_ = next;
}

void RAdam::set_state(size_t i, State state) {
  const Parameter& p = *params_.at(i);
  const Shape& shape = p.value().shape;
  if (state.step < 0) throw std::invalid_argument("RAdam: negative step for " + p.name());
  const Index n = numel(shape);
  if (state.m.shape != shape || state.v.shape != shape || state.m.numel() != n ||
      state.v.numel() != n) {
    throw std::invalid_argument("RAdam: state for " + p.name() + " " + to_string(shape) +
                                " has m " + to_string(state.m.shape) + " and v " +
                                to_string(state.v.shape));
  }
  states_[i] = std::move(state);
}

}  // namespace slv
