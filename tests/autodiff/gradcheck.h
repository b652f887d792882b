// Finite-difference gradient check of float32 ops against float64 references.
//
// gradcheck() runs the float32 builder under a recording tape, compares its
// forward value with the float64 reference, seeds backward with a fixed random
// cotangent r per output, and compares every analytic input gradient with the
// central difference of L = sum_o <r_o, reference(inputs)_o> computed in
// float64. Inputs that do not require a gradient must not receive one.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <random>
#include <vector>

#include "autodiff/ops.h"
#include "autodiff/reference_ops.h"

namespace gc {

using Vars = std::vector<slv::Var>;
using Refs = std::vector<ref::RefTensor>;

struct GradInput {
  slv::Tensor value;
  bool requires_grad = true;
};
// An input whose gradient is checked, and one that must not get a gradient.
inline GradInput wrt(slv::Tensor t) {
  return {std::move(t), true};
}
inline GradInput fixed(slv::Tensor t) {
  return {std::move(t), false};
}

struct Tolerances {
  // Forward: |y - y_ref| <= forward_atol * max|y_ref| + forward_rtol * |y_ref|.
  double forward_rtol = 1e-4;
  double forward_atol = 1e-5;
  // Gradient: |a - n| <= atol * scale + rtol * max(|a|, |n|), where scale is the
  // largest |n| of that input (floored at 1e-2 of the largest |n| of all inputs,
  // so an input whose true gradient is ~0 is judged against float32 noise;
  // 1 when every true gradient is 0).
  double rtol = 1e-3;
  double atol = 1e-4;
  // Central-difference step, relative to max(1, max|x|) of the perturbed input.
  double eps = 1e-6;
  unsigned seed = 20240611;  // cotangent r
};

using Builder = std::function<slv::Var(const Vars&)>;
using Reference = std::function<ref::RefTensor(const Refs&)>;
using MultiBuilder = std::function<Vars(const Vars&)>;
using MultiReference = std::function<Refs(const Refs&)>;

::testing::AssertionResult gradcheck(const std::vector<GradInput>& inputs, const Builder& builder,
                                     const Reference& reference, const Tolerances& tol = {});
// Several outputs (e.g. an LSTM's h and c): each is seeded with its own r.
::testing::AssertionResult gradcheck_multi(const std::vector<GradInput>& inputs,
                                           const MultiBuilder& builder,
                                           const MultiReference& reference,
                                           const Tolerances& tol = {});

// Forward-only comparison, same rule as the forward part of gradcheck.
::testing::AssertionResult forward_matches(const slv::Tensor& actual,
                                           const ref::RefTensor& expected, double rtol = 1e-4,
                                           double atol = 1e-5);

// A WKV state (aa, bb, pp) [B, 3, C] is only defined up to its scale:
// (aa e^d, bb e^d, pp - d) is the same state. Compares the real numerator and
// denominator, a = aa e^pp and b = bb e^pp, as aa e^(pp - pp_ref) against
// aa_ref (likewise bb), relative to max(1, |aa_ref|).
::testing::AssertionResult wkv_state_matches(const slv::Tensor& state,
                                             const ref::RefTensor& expected, double tol = 1e-4);

// ---- Conversions and random inputs -----------------------------------------
ref::RefTensor to_ref(const slv::Tensor& t);
slv::Tensor to_tensor(const ref::RefTensor& r);  // rounds to float32

class Rng {
 public:
  explicit Rng(unsigned seed) : engine_(seed) {}
  // Uniform in [lo, hi).
  slv::Tensor uniform(slv::Shape shape, float lo = -1.f, float hi = 1.f);
  // |x| uniform in [margin, hi) with a random sign: keeps relu-like kinks out of
  // the finite-difference stencil.
  slv::Tensor away_from_zero(slv::Shape shape, float margin, float hi = 1.f);
  std::mt19937& engine() { return engine_; }

 private:
  std::mt19937 engine_;
};

}  // namespace gc
