// The few-rows kernels behind linear (skinny_gemm.h) against a double-precision
// product, for every row count, widths that are not whole vectors or whole row
// blocks, and on one and two threads; and linear's own use of them.
#include <gtest/gtest.h>

#include <random>

#include "autodiff/ops.h"
#include "autodiff/skinny_gemm.h"

namespace slv {
namespace {

using MatrixXdRow = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

MatrixXdRow random_matrix(Index rows, Index cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> dist(-1.0, 1.0);
  MatrixXdRow m(rows, cols);
  for (Index i = 0; i < m.size(); ++i) m.data()[i] = static_cast<float>(dist(rng));
  return m;
}

std::vector<float> as_floats(const MatrixXdRow& m) {
  return std::vector<float>(m.data(), m.data() + m.size());
}

// Worst |a - b| relative to the largest |b|.
double relative_error(const std::vector<float>& a, const MatrixXdRow& b) {
  double worst = 0;
  for (Index i = 0; i < b.size(); ++i) worst = std::max(worst, std::abs(a[i] - b.data()[i]));
  return worst / b.cwiseAbs().maxCoeff();
}

TEST(SkinnyGemm, MatchesADoublePrecisionProductForEveryRowCount) {
  // Neither a whole number of vectors (4, 8 or 16 floats) nor of 64-row blocks.
  const Index n = 203, k = 77;
  const MatrixXdRow w = random_matrix(n, k, 1);
  const std::vector<float> wf = as_floats(w);
  for (int threads : {1, 2}) {
    set_num_threads(threads);
    for (Index rows = 1; rows <= detail::kSkinnyMaxRows; ++rows) {
      SCOPED_TRACE(testing::Message() << rows << " rows, " << threads << " threads");
      const MatrixXdRow x = random_matrix(rows, k, 2), g = random_matrix(rows, n, 3);
      const MatrixXdRow gx0 = random_matrix(rows, k, 4);
      std::vector<float> y(rows * n, 0.0f), gx = as_floats(gx0);
      detail::skinny_times_transposed(as_floats(x).data(), rows, wf.data(), n, k, y.data());
      detail::skinny_times_add(as_floats(g).data(), rows, wf.data(), n, k, gx.data());
      EXPECT_LT(relative_error(y, x * w.transpose()), 1e-5);
      EXPECT_LT(relative_error(gx, gx0 + g * w), 1e-5);  // added to what was there
    }
  }
  set_num_threads(1);
}

TEST(SkinnyGemm, LinearUsesItForLargeWeightsWithTheSameResults) {
  // 12 tokens through a 700 x 600 weight (over the 256k threshold); the input
  // gradient of sum(y * r) is r * w.
  const Index rows = 12, n = 700, k = 600;
  ASSERT_TRUE(detail::use_skinny(rows, n, k));
  const MatrixXdRow x = random_matrix(rows, k, 5), w = random_matrix(n, k, 6),
                    b = random_matrix(1, n, 7), r = random_matrix(rows, n, 8);
  Var xv(Tensor({rows, k}, Eigen::Map<const Eigen::ArrayXf>(as_floats(x).data(), x.size())), true);
  const Var wv(Tensor({n, k}, Eigen::Map<const Eigen::ArrayXf>(as_floats(w).data(), w.size())));
  const Var bv(Tensor({n}, Eigen::Map<const Eigen::ArrayXf>(as_floats(b).data(), n)));
  Tape tape;
  Var y;
  {
    Recording on(tape);
    y = ops::linear(xv, wv, bv);
  }
  tape.backward(y,
                Tensor({rows, n}, Eigen::Map<const Eigen::ArrayXf>(as_floats(r).data(), r.size())));
  const MatrixXdRow expected_y = (x * w.transpose()).rowwise() + b.row(0);
  const Tensor& yt = y.value();
  EXPECT_LT(relative_error(std::vector<float>(yt.ptr(), yt.ptr() + yt.numel()), expected_y), 1e-5);
  const Tensor& gx = xv.grad();
  EXPECT_LT(relative_error(std::vector<float>(gx.ptr(), gx.ptr() + gx.numel()), r * w), 1e-5);
}

}  // namespace
}  // namespace slv
