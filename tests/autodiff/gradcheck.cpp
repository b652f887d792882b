#include "autodiff/gradcheck.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <sstream>

namespace gc {

namespace {

std::string shape_string(const std::vector<long>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

std::vector<long> as_long(const slv::Shape& shape) {
  return {shape.begin(), shape.end()};
}

double max_abs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

// L = sum over outputs of <r, reference(inputs)>.
double seeded_loss(const MultiReference& reference, const Refs& inputs, const Refs& seeds) {
  const Refs outs = reference(inputs);
  double loss = 0;
  for (size_t o = 0; o < outs.size(); ++o) {
    for (long e = 0; e < outs[o].numel(); ++e) loss += seeds[o].data[e] * outs[o].data[e];
  }
  return loss;
}

}  // namespace

ref::RefTensor to_ref(const slv::Tensor& t) {
  ref::RefTensor r(as_long(t.shape));
  for (long i = 0; i < r.numel(); ++i) r.data[i] = t.data[i];
  return r;
}

slv::Tensor to_tensor(const ref::RefTensor& r) {
  slv::Tensor t(slv::Shape(r.shape.begin(), r.shape.end()));
  for (long i = 0; i < r.numel(); ++i) t.data[i] = static_cast<float>(r.data[i]);
  return t;
}

slv::Tensor Rng::uniform(slv::Shape shape, float lo, float hi) {
  slv::Tensor t(std::move(shape));
  std::uniform_real_distribution<float> dist(lo, hi);
  for (slv::Index i = 0; i < t.numel(); ++i) t.data[i] = dist(engine_);
  return t;
}

slv::Tensor Rng::away_from_zero(slv::Shape shape, float margin, float hi) {
  slv::Tensor t = uniform(std::move(shape), margin, hi);
  std::bernoulli_distribution negative(0.5);
  for (slv::Index i = 0; i < t.numel(); ++i) {
    if (negative(engine_)) t.data[i] = -t.data[i];
  }
  return t;
}

::testing::AssertionResult forward_matches(const slv::Tensor& actual,
                                           const ref::RefTensor& expected, double rtol,
                                           double atol) {
  if (as_long(actual.shape) != expected.shape) {
    return ::testing::AssertionFailure() << "forward shape " << shape_string(as_long(actual.shape))
                                         << ", reference " << shape_string(expected.shape);
  }
  double scale = max_abs(expected.data);
  if (scale == 0) scale = 1;
  long bad = 0;
  std::ostringstream detail;
  for (long i = 0; i < expected.numel(); ++i) {
    const double a = actual.data[i], e = expected.data[i];
    const double limit = atol * scale + rtol * std::abs(e);
    if (!std::isfinite(a) || !(std::abs(a - e) <= limit)) {
      if (bad++ < 6) detail << "\n  [" << i << "] float32 " << a << " reference " << e;
    }
  }
  if (bad) {
    return ::testing::AssertionFailure()
           << bad << " of " << expected.numel() << " forward values differ (rtol " << rtol
           << ", atol " << atol << " * " << scale << "):" << detail.str();
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult wkv_state_matches(const slv::Tensor& state,
                                             const ref::RefTensor& expected, double tol) {
  if (as_long(state.shape) != expected.shape || expected.rank() != 3 || expected.shape[1] != 3) {
    return ::testing::AssertionFailure() << "state shape " << shape_string(as_long(state.shape))
                                         << ", reference " << shape_string(expected.shape);
  }
  const long B = expected.shape[0], C = expected.shape[2];
  std::ostringstream detail;
  long bad = 0;
  for (long b = 0; b < B; ++b)
    for (long c = 0; c < C; ++c) {
      auto at = [&](int slot) { return (b * 3 + slot) * C + c; };
      const double pp = state.data[at(2)], pp_ref = expected.data[at(2)];
      const double rescale = std::exp(pp - pp_ref);
      for (int slot = 0; slot < 2; ++slot) {
        const double got = state.data[at(slot)] * rescale, want = expected.data[at(slot)];
        if (!std::isfinite(pp) || !(std::abs(got - want) <= tol * std::max(1.0, std::abs(want)))) {
          if (bad++ < 6) {
            detail << "\n  b " << b << " c " << c << (slot ? " bb" : " aa") << ": " << got
                   << " (pp " << pp << ") vs reference " << want << " (pp " << pp_ref << ")";
          }
        }
      }
    }
  if (bad) return ::testing::AssertionFailure() << bad << " state values differ:" << detail.str();
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult gradcheck_multi(const std::vector<GradInput>& inputs,
                                           const MultiBuilder& builder,
                                           const MultiReference& reference, const Tolerances& tol) {
  Vars vars;
  for (const GradInput& in : inputs) vars.emplace_back(in.value, in.requires_grad);
  slv::Tape tape;
  Vars outs;
  {
    slv::Recording on(tape);
    outs = builder(vars);
  }

  Refs ref_inputs;
  for (const GradInput& in : inputs) ref_inputs.push_back(to_ref(in.value));
  const Refs ref_outs = reference(ref_inputs);
  if (ref_outs.size() != outs.size()) {
    return ::testing::AssertionFailure()
           << "builder gives " << outs.size() << " outputs, reference " << ref_outs.size();
  }
  for (size_t o = 0; o < outs.size(); ++o) {
    auto same = forward_matches(outs[o].value(), ref_outs[o], tol.forward_rtol, tol.forward_atol);
    if (!same) return ::testing::AssertionFailure() << "output " << o << ": " << same.message();
  }

  const bool any_grad = std::any_of(inputs.begin(), inputs.end(),
                                    [](const GradInput& in) { return in.requires_grad; });
  if (!any_grad) {
    // Nothing to differentiate: the ops must not record or mark outputs.
    if (tape.size() != 0) {
      return ::testing::AssertionFailure() << "no input requires a gradient, yet " << tape.size()
                                           << " backward steps were recorded";
    }
    for (const slv::Var& out : outs) {
      if (out.requires_grad()) return ::testing::AssertionFailure() << "output requires grad";
    }
    return ::testing::AssertionSuccess();
  }

  // Fixed random cotangents, exactly representable in float32 and float64.
  std::mt19937 engine(tol.seed);
  std::uniform_real_distribution<float> dist(-1.f, 1.f);
  std::vector<slv::Tensor> seeds;
  Refs ref_seeds;
  for (const slv::Var& out : outs) {
    slv::Tensor r(out.shape());
    for (slv::Index i = 0; i < r.numel(); ++i) r.data[i] = dist(engine);
    ref_seeds.push_back(to_ref(r));
    seeds.push_back(std::move(r));
  }
  // Tape::backward seeds one output; the others get their cotangent added to
  // their gradient buffer first, which the recorded kernels then read.
  int main = -1;
  for (size_t o = 0; o < outs.size(); ++o) {
    if (!outs[o].requires_grad()) continue;
    if (main < 0) {
      main = static_cast<int>(o);
    } else {
      outs[o].grad().data += seeds[o].data;
    }
  }
  if (main < 0) return ::testing::AssertionFailure() << "inputs require grad but no output does";
  tape.backward(outs[main], seeds[main]);

  // Central differences of the float64 seeded loss for every checked element.
  std::vector<std::vector<double>> numeric(inputs.size());
  double global_scale = 0;
  for (size_t i = 0; i < inputs.size(); ++i) {
    if (!inputs[i].requires_grad) continue;
    const double h = tol.eps * std::max(1.0, max_abs(ref_inputs[i].data));
    Refs probe = ref_inputs;
    numeric[i].resize(probe[i].numel());
    for (long e = 0; e < probe[i].numel(); ++e) {
      const double x = ref_inputs[i].data[e];
      probe[i].data[e] = x + h;
      const double up = seeded_loss(reference, probe, ref_seeds);
      probe[i].data[e] = x - h;
      const double down = seeded_loss(reference, probe, ref_seeds);
      probe[i].data[e] = x;
      numeric[i][e] = (up - down) / (2 * h);
    }
    global_scale = std::max(global_scale, max_abs(numeric[i]));
  }

  std::ostringstream detail;
  long bad = 0, checked = 0;
  double worst = 0;  // largest |a - n| / limit, printed with GRADCHECK_VERBOSE=1
  for (size_t i = 0; i < inputs.size(); ++i) {
    const slv::Var& v = vars[i];
    if (!inputs[i].requires_grad) {
      if (v.has_grad()) {
        ++bad;
        detail << "\n  input " << i << " does not require grad but received a gradient";
      }
      continue;
    }
    if (!v.has_grad()) {
      // Treated as a zero gradient below; say so, it is the likely cause.
      detail << "\n  input " << i << " requires grad but received none";
    }
    const std::vector<double> zeros(numeric[i].size(), 0.0);
    std::vector<double> analytic = zeros;
    if (v.has_grad()) {
      if (v.grad().shape != v.shape()) {
        return ::testing::AssertionFailure() << "input " << i << " gradient has the wrong shape";
      }
      for (long e = 0; e < static_cast<long>(analytic.size()); ++e) analytic[e] = v.grad().data[e];
    }
    double scale = std::max(max_abs(numeric[i]), 1e-2 * global_scale);
    if (scale == 0) scale = 1;  // every true gradient is 0: judge on an absolute scale
    for (size_t e = 0; e < analytic.size(); ++e) {
      const double a = analytic[e], n = numeric[i][e];
      const double limit = tol.atol * scale + tol.rtol * std::max(std::abs(a), std::abs(n));
      ++checked;
      if (limit > 0) worst = std::max(worst, std::abs(a - n) / limit);
      if (!std::isfinite(a) || !(std::abs(a - n) <= limit)) {
        if (bad++ < 8) {
          detail << "\n  input " << i << " " << shape_string(ref_inputs[i].shape) << " element "
                 << e << ": analytic " << a << ", numeric " << n << ", |diff| " << std::abs(a - n)
                 << " > " << limit;
        }
      }
    }
  }
  if (std::getenv("GRADCHECK_VERBOSE")) {
    std::cout << "[gradcheck] " << checked << " elements, worst |a-n| / tolerance = " << worst
              << "\n";
  }
  if (bad) {
    return ::testing::AssertionFailure()
           << bad << " of " << checked << " gradient elements are wrong (rtol " << tol.rtol
           << ", atol " << tol.atol << "):" << detail.str();
  }
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult gradcheck(const std::vector<GradInput>& inputs, const Builder& builder,
                                     const Reference& reference, const Tolerances& tol) {
  return gradcheck_multi(
      inputs, [&](const Vars& v) { return Vars{builder(v)}; },
      [&](const Refs& r) { return Refs{reference(r)}; }, tol);
}

}  // namespace gc
