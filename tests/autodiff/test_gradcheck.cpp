// Tests of the gradient-check harness itself: it must accept a correct
// backward and reject the typical mistakes (missing factor, transposed index,
// gradient written into a frozen input, wrong forward). The ops here are
// hand-made with the op_helpers plumbing, so the harness is tested without
// relying on any kernel under test.
#include <gtest/gtest.h>

#include "autodiff/gradcheck.h"
#include "autodiff/op_helpers.h"

namespace {

using gc::Refs;
using gc::Vars;
using slv::Tensor;
using slv::Var;

enum class Bug { kNone, kMissingFactor, kTransposed, kTouchesFrozen };

// y = x^2 elementwise; kMissingFactor drops the 2 of dy/dx = 2x.
Var square(const Var& x, Bug bug) {
  Tensor y(x.shape());
  y.data = x.value().data.square();
  const bool record = slv::detail::should_record({&x});
  Var out = slv::detail::make_output(std::move(y), record);
  if (record) {
    slv::detail::record_backward([x, out, bug] {
      const float factor = bug == Bug::kMissingFactor ? 1.f : 2.f;
      x.grad().data += factor * x.value().data * out.grad().data;
    });
  }
  return out;
}

// y_i = sum_j A_ij x_j with A [N, N]; kTransposed uses A_ji in dx;
// kTouchesFrozen writes a gradient into A even when A is frozen.
Var matvec(const Var& a, const Var& x, Bug bug) {
  const slv::Index n = x.value().numel();
  Tensor y({n});
  for (slv::Index i = 0; i < n; ++i)
    for (slv::Index j = 0; j < n; ++j) y.data[i] += a.value().data[i * n + j] * x.value().data[j];
  const bool record = slv::detail::should_record({&a, &x});
  Var out = slv::detail::make_output(std::move(y), record);
  if (record) {
    slv::detail::record_backward([a, x, out, n, bug] {
      const Tensor& gy = out.grad();
      if (x.requires_grad()) {
        Tensor& gx = x.grad();
        for (slv::Index i = 0; i < n; ++i)
          for (slv::Index j = 0; j < n; ++j) {
            const float aij =
                bug == Bug::kTransposed ? a.value().data[j * n + i] : a.value().data[i * n + j];
            gx.data[j] += aij * gy.data[i];
          }
      }
      if (a.requires_grad() || bug == Bug::kTouchesFrozen) {
        Tensor& ga = a.grad();
        for (slv::Index i = 0; i < n; ++i)
          for (slv::Index j = 0; j < n; ++j) ga.data[i * n + j] += gy.data[i] * x.value().data[j];
      }
    });
  }
  return out;
}

ref::RefTensor ref_matvec(const ref::RefTensor& a, const ref::RefTensor& x) {
  return ref::reshape(ref::matmul(a, ref::reshape(x, {-1, 1})), {-1});
}

TEST(GradCheckHarness, AcceptsACorrectBackward) {
  gc::Rng rng(1);
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({3, 4}))}, [](const Vars& v) { return square(v[0], Bug::kNone); },
      [](const Refs& r) { return ref::mul(r[0], r[0]); }));
  EXPECT_TRUE(gc::gradcheck(
      {gc::wrt(rng.uniform({4, 4})), gc::wrt(rng.uniform({4}))},
      [](const Vars& v) { return matvec(v[0], v[1], Bug::kNone); },
      [](const Refs& r) { return ref_matvec(r[0], r[1]); }));
}

TEST(GradCheckHarness, RejectsAMissingFactor) {
  gc::Rng rng(2);
  EXPECT_FALSE(gc::gradcheck(
      {gc::wrt(rng.uniform({3, 4}))},
      [](const Vars& v) { return square(v[0], Bug::kMissingFactor); },
      [](const Refs& r) { return ref::mul(r[0], r[0]); }));
}

TEST(GradCheckHarness, RejectsATransposedIndex) {
  gc::Rng rng(3);
  EXPECT_FALSE(gc::gradcheck(
      {gc::fixed(rng.uniform({4, 4})), gc::wrt(rng.uniform({4}))},
      [](const Vars& v) { return matvec(v[0], v[1], Bug::kTransposed); },
      [](const Refs& r) { return ref_matvec(r[0], r[1]); }));
}

TEST(GradCheckHarness, RejectsAGradientInAFrozenInput) {
  gc::Rng rng(4);
  EXPECT_FALSE(gc::gradcheck(
      {gc::fixed(rng.uniform({4, 4})), gc::wrt(rng.uniform({4}))},
      [](const Vars& v) { return matvec(v[0], v[1], Bug::kTouchesFrozen); },
      [](const Refs& r) { return ref_matvec(r[0], r[1]); }));
}

TEST(GradCheckHarness, RejectsAWrongForward) {
  gc::Rng rng(5);
  EXPECT_FALSE(gc::gradcheck(
      {gc::wrt(rng.uniform({3, 4}))}, [](const Vars& v) { return square(v[0], Bug::kNone); },
      [](const Refs& r) { return ref::scale(ref::mul(r[0], r[0]), 1.001); }));
}

TEST(GradCheckHarness, RejectsAGradientOffByThreeTenthsOfAPercent) {
  // The tolerance must be tight enough for small relative errors, not only for
  // gross ones: scale the backward by 1.003 through a scaled reference.
  gc::Rng rng(6);
  gc::Tolerances tol;
  tol.forward_rtol = 1e-2;  // let the 0.3% forward difference through
  EXPECT_FALSE(gc::gradcheck(
      {gc::wrt(rng.uniform({3, 4}, 0.5f, 1.f))},
      [](const Vars& v) { return square(v[0], Bug::kNone); },
      [](const Refs& r) { return ref::scale(ref::mul(r[0], r[0]), 1.003); }, tol));
}

}  // namespace
