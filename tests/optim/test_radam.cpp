// RAdam against a scalar double-precision reference written from the paper's
// Algorithm 2 (with PyTorch's rho_t > 5 switch and eps placement).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "optim/radam.h"

namespace slv {
namespace {

// rho_t from its definition, with beta2^t by repeated multiplication (the
// optimiser uses std::pow).
double reference_rho(int t, double beta2) {
  double beta2_t = 1.0;
  for (int i = 0; i < t; ++i) beta2_t *= beta2;
  const double rho_inf = 2.0 / (1.0 - beta2) - 1.0;
  return rho_inf - 2.0 * t * beta2_t / (1.0 - beta2_t);
}

// One parameter's RAdam, one scalar at a time, in double: each quantity of
// Algorithm 2 is computed by name, nothing is folded together.
struct Reference {
  RAdamOptions o;
  std::vector<double> theta, m, v;
  int t = 0;

  Reference(RAdamOptions options, const Tensor& init) : o(options) {
    for (Index k = 0; k < init.numel(); ++k) theta.push_back(init.data[k]);
    m.assign(theta.size(), 0.0);
    v.assign(theta.size(), 0.0);
  }

  void step(const std::vector<double>& grad) {
    ++t;
    const double rho_inf = 2.0 / (1.0 - o.beta2) - 1.0;
    const double rho_t = reference_rho(t, o.beta2);
    const double beta1_t = std::pow(o.beta1, t), beta2_t = std::pow(o.beta2, t);
    for (size_t k = 0; k < theta.size(); ++k) {
      const double g = grad[k] + o.weight_decay * theta[k];
      m[k] = o.beta1 * m[k] + (1.0 - o.beta1) * g;
      v[k] = o.beta2 * v[k] + (1.0 - o.beta2) * g * g;
      const double m_hat = m[k] / (1.0 - beta1_t);
      if (rho_t > 5.0) {
        const double l = std::sqrt(1.0 - beta2_t) / (std::sqrt(v[k]) + o.eps);
        const double r = std::sqrt((rho_t - 4.0) * (rho_t - 2.0) * rho_inf /
                                   ((rho_inf - 4.0) * (rho_inf - 2.0) * rho_t));
        theta[k] -= o.lr * m_hat * r * l;
      } else {
        theta[k] -= o.lr * m_hat;
      }
    }
  }
};

// |actual - expected| within `rel` of |expected|, or of `floor` near zero.
void expect_close(const Eigen::ArrayXf& actual, const std::vector<double>& expected, double rel,
                  double floor, const char* what, int t) {
  ASSERT_EQ(actual.size(), static_cast<Index>(expected.size()));
  for (size_t k = 0; k < expected.size(); ++k) {
    const double tol = rel * std::max(std::abs(expected[k]), floor);
    EXPECT_NEAR(actual[k], expected[k], tol) << what << " element " << k << " at step " << t;
  }
}

std::vector<double> to_double(const Eigen::ArrayXf& a) {
  return {a.data(), a.data() + a.size()};
}

Parameter random_parameter(const char* name, Shape shape, std::mt19937& rng, float scale) {
  std::uniform_real_distribution<float> u(-scale, scale);
  Tensor t(std::move(shape));
  for (Index k = 0; k < t.numel(); ++k) t.data[k] = u(rng);
  return Parameter(name, std::move(t));
}

// Runs `steps` steps of the optimiser and the reference side by side on three
// parameters with a fixed pseudo-random gradient sequence (different scale per
// parameter, plus a per-element bias so the parameters drift), and compares
// parameters and both moments after every step.
void check_trajectory(RAdamOptions options, int steps) {
  std::mt19937 rng(1234);
  std::vector<Parameter> params;
  params.push_back(random_parameter("a", {1}, rng, 0.5f));
  params.push_back(random_parameter("b", {2, 3}, rng, 0.5f));
  params.push_back(random_parameter("c", {4}, rng, 0.5f));
  const float grad_scale[] = {1.0f, 1e-3f, 30.0f};
  std::vector<Reference> refs;
  std::vector<Parameter*> ptrs;
  for (Parameter& p : params) {
    refs.emplace_back(options, p.value());
    ptrs.push_back(&p);
  }
  RAdam opt(ptrs, options);
  std::uniform_real_distribution<float> noise(-1.0f, 1.0f);

  for (int t = 1; t <= steps; ++t) {
    for (size_t i = 0; i < params.size(); ++i) {
      Tensor& g = params[i].var().grad();
      for (Index k = 0; k < g.numel(); ++k) {
        g.data[k] = grad_scale[i] * (0.3f * static_cast<float>(k % 3) - 0.2f + noise(rng));
      }
      refs[i].step(to_double(g.data));
    }
    opt.step();
    for (size_t i = 0; i < params.size(); ++i) {
      // Floors: theta starts at scale 0.5, and m cancels towards zero where
      // the gradients change sign, so it is compared at its gradients' scale.
      expect_close(params[i].value().data, refs[i].theta, 1e-5, 0.1, "theta", t);
      expect_close(opt.state(i).m.data, refs[i].m, 1e-5, 0.1 * grad_scale[i], "m", t);
      expect_close(opt.state(i).v.data, refs[i].v, 1e-5, 0.0, "v", t);
      EXPECT_EQ(opt.state(i).step, t);
    }
    opt.zero_grad();
  }
  EXPECT_EQ(opt.steps(), steps);
}

TEST(RAdam, RectificationStartsAtStepSixForDefaultBeta2) {
  // rho_5 = 4.996 and rho_6 = 5.994: PyTorch's `rho_t > 5` first rectifies at
  // t = 6 (the paper's `rho_t > 4` would at t = 5).
  EXPECT_NEAR(reference_rho(1, 0.999), 1.0, 1e-9);
  for (int t = 1; t <= 5; ++t) EXPECT_LE(reference_rho(t, 0.999), 5.0) << t;
  EXPECT_GT(reference_rho(5, 0.999), 4.0);
  EXPECT_GT(reference_rho(6, 0.999), 5.0);

  // With a constant gradient m_hat = g exactly, so the unrectified steps move
  // by lr * g and the first rectified step by about lr * r_6 (r_6 ~ 0.026).
  RAdamOptions o;
  Parameter p("w", Tensor::of({1}, {0.0f}));
  RAdam opt({&p}, o);
  Reference ref(o, p.value());
  const float g = 0.5f;
  for (int t = 1; t <= 8; ++t) {
    const float before = p.value().data[0];
    p.var().grad().data[0] = g;
    opt.step();
    ref.step({g});
    const double moved = before - p.value().data[0];
    if (t <= 5) {
      EXPECT_NEAR(moved, o.lr * g, 1e-5 * o.lr * g) << "unrectified step " << t;
    } else {
      EXPECT_LT(moved, 0.1 * o.lr * g) << "rectified step " << t;
      EXPECT_GT(moved, 0.0) << t;
    }
    expect_close(p.value().data, ref.theta, 1e-5, 0.0, "theta", t);
  }
}

TEST(RAdam, MatchesReferenceWithDefaults) {
  check_trajectory(RAdamOptions{}, 30);
}

TEST(RAdam, MatchesReferenceOverManySteps) {
  // float drift grows with lr * steps; 200 steps at 1e-2 stay well inside 1e-5.
  RAdamOptions o;
  o.lr = 1e-2;
  check_trajectory(o, 200);
}

TEST(RAdam, MatchesReferenceWithOtherBetas) {
  // rho_inf = 199 here, so r_t approaches 1 within the run; beta2 = 0.9 has
  // rho_inf = 19 and eps = 1e-3 makes eps visible for the 1e-3-scaled parameter.
  RAdamOptions o;
  o.lr = 0.05;
  o.beta1 = 0.8;
  o.beta2 = 0.99;
  check_trajectory(o, 60);
  o.beta2 = 0.9;
  o.eps = 1e-3;
  check_trajectory(o, 40);
}

TEST(RAdam, StaysFiniteWhenSecondMomentIsDenormalAndEpsZero) {
  // g = 1e-19 makes v ~ 1e-41, a float denormal. A sqrt that flushes denormals
  // to zero (Eigen's fast vectorised one) would divide m by 0 here.
  RAdamOptions o;
  o.eps = 0.0;
  // 64 elements, so that vectorised code paths are taken.
  Parameter p("w", Tensor::zeros({64}));
  RAdam opt({&p}, o);
  Reference ref(o, p.value());
  for (int t = 1; t <= 10; ++t) {
    p.var().grad().data.setConstant(1e-19f);
    opt.step();
    ref.step(std::vector<double>(64, static_cast<double>(1e-19f)));
    ASSERT_TRUE(p.value().data.allFinite()) << "step " << t;
  }
  // Denormals carry few significant bits, hence the loose tolerance.
  expect_close(p.value().data, ref.theta, 1e-2, 0.0, "theta", 10);
}

TEST(RAdam, FirstStepIsPlainGradientStep) {
  // t = 1: rho_1 = 1, unrectified, and m_hat = (1 - beta1) g / (1 - beta1) = g.
  std::mt19937 rng(7);
  Parameter p = random_parameter("w", {3, 4}, rng, 1.0f);
  const Eigen::ArrayXf before = p.value().data;
  Eigen::ArrayXf g(12);
  for (Index k = 0; k < 12; ++k) g[k] = std::uniform_real_distribution<float>(-2.0f, 2.0f)(rng);
  p.var().grad().data = g;
  RAdamOptions o;
  o.lr = 0.1;
  RAdam opt({&p}, o);
  opt.step();
  for (Index k = 0; k < 12; ++k) {
    const float expected = before[k] - 0.1f * g[k];
    EXPECT_NEAR(p.value().data[k], expected, 1e-6f * std::max(1.0f, std::abs(expected))) << k;
  }
}

TEST(RAdam, SkipsFrozenAndGradientlessParametersWithoutAdvancingThem) {
  Parameter trained("trained", Tensor::of({2}, {1.0f, -1.0f}));
  Parameter frozen("frozen", Tensor::of({2}, {2.0f, -2.0f}));
  Parameter idle("idle", Tensor::of({2}, {3.0f, -3.0f}));
  frozen.set_frozen(true);
  RAdamOptions o;
  o.lr = 0.1;
  RAdam opt({&trained, &frozen, &idle}, o);

  // A gradient left on a frozen parameter must not move it either.
  trained.var().grad().data << 0.5f, 0.5f;
  frozen.var().grad().data << 0.5f, 0.5f;
  opt.step();
  EXPECT_FLOAT_EQ(trained.value().data[0], 1.0f - 0.1f * 0.5f);
  EXPECT_EQ(frozen.value().data[0], 2.0f);
  EXPECT_EQ(frozen.value().data[1], -2.0f);
  EXPECT_EQ(idle.value().data[0], 3.0f);
  EXPECT_EQ(idle.value().data[1], -3.0f);
  EXPECT_FALSE(idle.var().has_grad()) << "step() must not allocate a gradient";
  EXPECT_EQ(opt.state(0).step, 1);
  EXPECT_EQ(opt.state(1).step, 0);
  EXPECT_EQ(opt.state(2).step, 0);
  EXPECT_TRUE((opt.state(2).m.data == 0.0f).all());

  opt.zero_grad();
  EXPECT_FALSE(trained.var().has_grad());
  EXPECT_FALSE(frozen.var().has_grad());
  EXPECT_FALSE(idle.var().has_grad());
  const float trained_before = trained.value().data[0];
  opt.step();  // nothing has a gradient: nothing moves, no state advances
  EXPECT_EQ(trained.value().data[0], trained_before);
  EXPECT_EQ(opt.state(0).step, 1);
  EXPECT_EQ(opt.steps(), 2);

  // The idle parameter's first update is its own step 1 (a plain gradient
  // step), although the optimiser has stepped twice.
  idle.var().grad().data << 0.25f, -0.25f;
  opt.step();
  EXPECT_EQ(opt.state(2).step, 1);
  EXPECT_FLOAT_EQ(idle.value().data[0], 3.0f - 0.1f * 0.25f);
  EXPECT_FLOAT_EQ(idle.value().data[1], -3.0f + 0.1f * 0.25f);
}

TEST(RAdam, WeightDecayMatchesReference) {
  // Quadratic loss 0.5 * a_k (theta_k - c_k)^2; each side differentiates at its
  // own parameters, so weight decay feeds back through theta on both.
  RAdamOptions o;
  o.lr = 0.02;
  o.weight_decay = 0.1;
  const std::vector<double> a = {1.0, 4.0, 0.5}, c = {2.0, -1.0, 0.5};
  Parameter p("w", Tensor::of({3}, {-1.0f, 1.0f, 3.0f}));
  RAdam opt({&p}, o);
  Reference ref(o, p.value());
  RAdamOptions no_decay = o;
  no_decay.weight_decay = 0.0;
  Reference ref_no_decay(no_decay, p.value());

  for (int t = 1; t <= 30; ++t) {
    Tensor& g = p.var().grad();
    std::vector<double> g_ref(3), g_no_decay(3);
    for (Index k = 0; k < 3; ++k) {
      g.data[k] = static_cast<float>(a[k]) * (p.value().data[k] - static_cast<float>(c[k]));
      g_ref[k] = a[k] * (ref.theta[k] - c[k]);
      g_no_decay[k] = a[k] * (ref_no_decay.theta[k] - c[k]);
    }
    const Eigen::ArrayXf grad_before = g.data;
    opt.step();
    ref.step(g_ref);
    ref_no_decay.step(g_no_decay);
    EXPECT_TRUE((p.var().grad().data == grad_before).all()) << "weight decay leaked into grad";
    expect_close(p.value().data, ref.theta, 1e-5, 1e-2, "theta", t);
    expect_close(opt.state(0).m.data, ref.m, 1e-5, 1e-3, "m", t);
    opt.zero_grad();
  }
  // The decay must matter at this scale, or the comparison above shows nothing.
  EXPECT_GT(std::abs(ref.theta[2] - ref_no_decay.theta[2]), 1e-3);
}

// Two parameters with a fixed quadratic gradient, for the checkpoint test.
struct Problem {
  std::unique_ptr<Parameter> w = std::make_unique<Parameter>("w", Tensor::of({2, 2}, {1, 2, 3, 4}));
  std::unique_ptr<Parameter> b = std::make_unique<Parameter>("b", Tensor::of({3}, {-1, 0, 1}));

  void set_grads() {
    w->var().grad().data = 2.0f * w->value().data - 1.0f;
    b->var().grad().data = b->value().data.square() - 0.5f;
  }
  void run(RAdam& opt, int steps) {
    for (int i = 0; i < steps; ++i) {
      set_grads();
      opt.step();
      opt.zero_grad();
    }
  }
};

TEST(RAdam, StateRestoreResumesExactly) {
  RAdamOptions o;
  o.lr = 0.05;
  Problem straight;
  RAdam opt_straight({straight.w.get(), straight.b.get()}, o);
  straight.run(opt_straight, 20);

  Problem first;
  RAdam opt_first({first.w.get(), first.b.get()}, o);
  first.run(opt_first, 10);

  // A fresh problem and optimiser, given the saved values and state. Steps 6-10
  // are rectified and 11-20 depend on m, v and the step count, so any piece of
  // state that is lost shows.
  Problem resumed;
  resumed.w->value() = first.w->value();
  resumed.b->value() = first.b->value();
  RAdam opt_resumed({resumed.w.get(), resumed.b.get()}, o);
  for (size_t i = 0; i < 2; ++i) opt_resumed.set_state(i, opt_first.state(i));
  opt_resumed.set_steps(opt_first.steps());
  resumed.run(opt_resumed, 10);

  EXPECT_TRUE((resumed.w->value().data == straight.w->value().data).all());
  EXPECT_TRUE((resumed.b->value().data == straight.b->value().data).all());
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(opt_resumed.state(i).step, 20);
    EXPECT_TRUE((opt_resumed.state(i).m.data == opt_straight.state(i).m.data).all());
    EXPECT_TRUE((opt_resumed.state(i).v.data == opt_straight.state(i).v.data).all());
  }
  EXPECT_EQ(opt_resumed.steps(), 20);

  // Without the state the same 10 steps end elsewhere.
  Problem cold;
  cold.w->value() = first.w->value();
  cold.b->value() = first.b->value();
  RAdam opt_cold({cold.w.get(), cold.b.get()}, o);
  cold.run(opt_cold, 10);
  EXPECT_FALSE((cold.w->value().data == straight.w->value().data).all());
}

TEST(RAdam, SetStateChecksShapes) {
  Parameter p("w", Tensor::zeros({2, 3}));
  RAdam opt({&p});
  EXPECT_THROW(opt.set_state(0, {1, Tensor::zeros({3, 2}), Tensor::zeros({2, 3})}),
               std::invalid_argument);
  EXPECT_THROW(opt.set_state(0, {1, Tensor::zeros({2, 3}), Tensor::zeros({6})}),
               std::invalid_argument);
  EXPECT_THROW(opt.set_state(0, {-1, Tensor::zeros({2, 3}), Tensor::zeros({2, 3})}),
               std::invalid_argument);
  Tensor bad_data = Tensor::zeros({2, 3});
  bad_data.data.resize(5);
  EXPECT_THROW(opt.set_state(0, {1, bad_data, Tensor::zeros({2, 3})}), std::invalid_argument);
  EXPECT_THROW(opt.set_state(1, {1, Tensor::zeros({2, 3}), Tensor::zeros({2, 3})}),
               std::out_of_range);
  EXPECT_THROW(opt.state(1), std::out_of_range);
  opt.set_state(0, {4, Tensor::full({2, 3}, 0.5f), Tensor::full({2, 3}, 0.25f)});
  EXPECT_EQ(opt.state(0).step, 4);
  EXPECT_EQ(opt.state(0).v.data[5], 0.25f);
}

TEST(RAdam, RejectsBadOptionsAndParameterLists) {
  Parameter p("w", Tensor::zeros({1}));
  RAdamOptions o;
  o.beta2 = 1.0;
  EXPECT_THROW(RAdam({&p}, o), std::invalid_argument);
  o = {};
  o.lr = -1.0;
  EXPECT_THROW(RAdam({&p}, o), std::invalid_argument);
  EXPECT_THROW(RAdam({&p, &p}), std::invalid_argument);
  EXPECT_THROW(RAdam({nullptr}), std::invalid_argument);
  RAdam opt({&p});
  EXPECT_THROW(opt.set_lr(-0.1), std::invalid_argument);
  opt.set_lr(0.5);
  EXPECT_EQ(opt.options().lr, 0.5);
}

TEST(RAdam, MinimisesQuadratic) {
  // f = 0.5 (x - c)^T A (x - c) with a coupled, badly scaled A.
  const Eigen::Matrix2f A{{10.0f, 2.0f}, {2.0f, 0.5f}};
  const Eigen::Vector2f c(1.0f, -2.0f);
  Parameter p("x", Tensor::of({2}, {-3.0f, 3.0f}));
  RAdamOptions o;
  o.lr = 0.05;
  RAdam opt({&p}, o);
  auto loss = [&] {
    const Eigen::Vector2f d = p.value().data.matrix() - c;
    return 0.5f * d.dot(A * d);
  };
  const float initial = loss();
  for (int t = 0; t < 2000; ++t) {
    p.var().grad().data = (A * (p.value().data.matrix() - c)).array();
    opt.step();
    opt.zero_grad();
  }
  EXPECT_LT(loss(), 1e-4f * initial);
  EXPECT_NEAR(p.value().data[0], c[0], 0.05f);
  EXPECT_NEAR(p.value().data[1], c[1], 0.05f);
}

}  // namespace
TEST(RAdam, LearningRateScaleMultipliesOneParametersStep) {
  Parameter a("a", Tensor::of({1}, {1.0f})), b("b", Tensor::of({1}, {1.0f}));
  RAdam opt({&a, &b}, RAdamOptions{0.1});
  opt.set_lr_scale(1, 3.0);
  a.var().grad().data[0] = 2.0f;
  b.var().grad().data[0] = 2.0f;
  opt.step();  // unrectified first step: theta -= lr * scale * g
  EXPECT_NEAR(a.value().data[0], 1.0f - 0.1f * 2.0f, 1e-6f);
  EXPECT_NEAR(b.value().data[0], 1.0f - 0.3f * 2.0f, 1e-6f);
  EXPECT_THROW(opt.set_lr_scale(0, 0.0), std::invalid_argument);
}

}  // namespace slv
