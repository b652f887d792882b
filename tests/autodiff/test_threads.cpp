// The ops that split work over threads give the same results on one thread
// and on two (up to the order of floating-point sums).
#include <gtest/gtest.h>

#include <random>

#include "autodiff/ops.h"

namespace slv {
namespace {

Tensor random_tensor(Shape shape, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> dist(-1.0f, 1.0f);
  Tensor t(std::move(shape));
  for (Index i = 0; i < t.numel(); ++i) t.data[i] = dist(rng);
  return t;
}

struct Result {
  Tensor y, gx, gw, gb;
};

Result conv_pass(bool transposed, int threads) {
  set_num_threads(threads);
  Var x(random_tensor({5, 4, 9, 11}, 1), true);
  Var w(random_tensor(transposed ? Shape{4, 6, 3, 3} : Shape{6, 4, 3, 3}, 2), true);
  Var b(random_tensor({6}, 3), true);
  Tape tape;
  Var y;
  {
    Recording on(tape);
    y = transposed ? ops::conv_transpose2d(x, w, b) : ops::conv2d(x, w, b);
  }
  tape.backward(y, random_tensor(y.shape(), 4));
  set_num_threads(1);
  return {y.value(), x.grad(), w.grad(), b.grad()};
}

void expect_close(const Tensor& a, const Tensor& b, const char* what) {
  ASSERT_EQ(a.shape, b.shape) << what;
  EXPECT_LE((a.data - b.data).abs().maxCoeff(), 1e-5f * std::max(1.0f, a.data.abs().maxCoeff()))
      << what;
}

TEST(Threads, ConvolutionsAgreeOnOneAndTwoThreads) {
  for (bool transposed : {false, true}) {
    const Result one = conv_pass(transposed, 1), two = conv_pass(transposed, 2);
    expect_close(one.y, two.y, "output");
    expect_close(one.gx, two.gx, "input gradient");
    expect_close(one.gw, two.gw, "weight gradient");
    expect_close(one.gb, two.gb, "bias gradient");
  }
}

TEST(Threads, WkvAgreesOnOneAndTwoThreads) {
  Tensor outputs[2];
  for (int threads : {1, 2}) {
    set_num_threads(threads);
    const Var w(random_tensor({8}, 5)), u(random_tensor({8}, 6));
    outputs[threads - 1] =
        ops::wkv(w, u, Var(random_tensor({3, 7, 8}, 7)), Var(random_tensor({3, 7, 8}, 8)))
            .y.value();
  }
  set_num_threads(1);
  EXPECT_TRUE((outputs[0].data == outputs[1].data).all());
}

}  // namespace
}  // namespace slv
