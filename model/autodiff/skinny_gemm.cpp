#include "autodiff/skinny_gemm.h"

#include <omp.h>

#include <algorithm>
#include <array>
#include <stdexcept>
#include <utility>
#include <vector>

#include "autodiff/simd.h"
#include "autodiff/tape.h"

namespace slv::detail {
namespace {

// w rows per block of the backward kernel: 64 rows of a 768-wide w are
// 192 KiB, which stay in L2 while every column chunk passes over them.
constexpr Index kRowBlock = 64;

// y[r, j] for j in [begin, end): Rows dot products per w row, over Cols w
// rows at a time so that each x vector loaded serves Cols rows of w.
template <int Rows, int Cols>
void forward_block(const float* x, const float* w, Index n, Index k, Index j, float* y) {
  const Index full = k / kVecWidth * kVecWidth;
  Vec acc[Cols][Rows] = {};
  for (Index c = 0; c < full; c += kVecWidth) {
    Vec wv[Cols];
    for (int q = 0; q < Cols; ++q) wv[q] = load(w + (j + q) * k + c);
    for (int r = 0; r < Rows; ++r) {
      const Vec xv = load(x + r * k + c);
      for (int q = 0; q < Cols; ++q) acc[q][r] += xv * wv[q];
    }
  }
  for (int q = 0; q < Cols; ++q) {
    const float* wj = w + (j + q) * k;
    for (int r = 0; r < Rows; ++r) {
      float s = horizontal_sum(acc[q][r]);
      for (Index c = full; c < k; ++c) s += x[r * k + c] * wj[c];
      y[r * n + j + q] = s;
    }
  }
}

template <int Rows>
void forward_rows(const float* x, const float* w, Index n, Index k, Index begin, Index end,
                  float* y) {
  // Two w rows at a time while their 2 x Rows accumulators, the x vector and the two w vectors
  // fit in the vector registers (Rows up to 14 with AVX-512, 6 with AVX2).
  constexpr int kCols = 2 * Rows + 3 <= kVecRegisters ? 2 : 1;
  Index j = begin;
  for (; j + kCols <= end; j += kCols) forward_block<Rows, kCols>(x, w, n, k, j, y);
  for (; j < end; ++j) forward_block<Rows, 1>(x, w, n, k, j, y);
}

// gx[r, :] += sum over j in [begin, end) of gt[j, r] w[j, :], gt = g transposed
// so that the Rows factors of one w row sit together.
template <int Rows>
void backward_rows(const float* gt, const float* w, Index k, Index begin, Index end, float* gx) {
  const Index full = k / kVecWidth * kVecWidth;
  for (Index block = begin; block < end; block += kRowBlock) {
    const Index block_end = std::min(end, block + kRowBlock);
    for (Index c = 0; c < full; c += kVecWidth) {
      Vec acc[Rows];
      for (int r = 0; r < Rows; ++r) acc[r] = load(gx + r * k + c);
      for (Index j = block; j < block_end; ++j) {
        const Vec wv = load(w + j * k + c);
        for (int r = 0; r < Rows; ++r) acc[r] += gt[j * Rows + r] * wv;
      }
      for (int r = 0; r < Rows; ++r) store(gx + r * k + c, acc[r]);
    }
    for (Index j = block; j < block_end; ++j)
      for (int r = 0; r < Rows; ++r)
        for (Index c = full; c < k; ++c) gx[r * k + c] += gt[j * Rows + r] * w[j * k + c];
  }
}

using ForwardKernel = void (*)(const float*, const float*, Index, Index, Index, Index, float*);
using BackwardKernel = void (*)(const float*, const float*, Index, Index, Index, float*);

// Kernels by row count 1..16: entry r - 1 is the kernel for r rows.
template <std::size_t... R>
constexpr std::array<ForwardKernel, sizeof...(R)> forward_kernels(std::index_sequence<R...>) {
  return {forward_rows<R + 1>...};
}
template <std::size_t... R>
constexpr std::array<BackwardKernel, sizeof...(R)> backward_kernels(std::index_sequence<R...>) {
  return {backward_rows<R + 1>...};
}
constexpr auto kRowCounts = std::make_index_sequence<kSkinnyMaxRows>();
constexpr auto kForwardKernels = forward_kernels(kRowCounts);
constexpr auto kBackwardKernels = backward_kernels(kRowCounts);

void check_rows(Index rows) {
  if (rows < 1 || rows > kSkinnyMaxRows) throw std::logic_error("skinny GEMM takes 1 to 16 rows");
}

// Threads worth using for a w of n x k: below about 64k weights a parallel
// region costs more than it saves.
int threads_for(Index n, Index k) {
  if (omp_in_parallel() || n * k < (Index{1} << 16)) return 1;
  return static_cast<int>(std::min<Index>(num_threads(), n));
}

// [begin, end) of thread t's share of n rows, in whole blocks of `align`.
std::pair<Index, Index> share(Index n, int threads, int t, Index align) {
  const Index blocks = (n + align - 1) / align;
  const Index begin = blocks * t / threads * align, end = blocks * (t + 1) / threads * align;
  return {std::min(begin, n), std::min(end, n)};
}

}  // namespace

bool use_skinny(Index rows, Index n, Index k) {
  return rows <= kSkinnyMaxRows && n * k >= (Index{1} << 18);
}

void skinny_times_transposed(const float* x, Index rows, const float* w, Index n, Index k,
                             float* y) {
  check_rows(rows);
  const ForwardKernel kernel = kForwardKernels[rows - 1];
  const int threads = threads_for(n, k);
  if (threads == 1) return kernel(x, w, n, k, 0, n, y);
#pragma omp parallel num_threads(threads)
  {
    const auto [begin, end] = share(n, threads, omp_get_thread_num(), 1);
    kernel(x, w, n, k, begin, end, y);
  }
}

void skinny_times_add(const float* g, Index rows, const float* w, Index n, Index k, float* gx) {
  check_rows(rows);
  std::vector<float> gt(n * rows);
  for (Index r = 0; r < rows; ++r)
    for (Index j = 0; j < n; ++j) gt[j * rows + r] = g[r * n + j];
  const BackwardKernel kernel = kBackwardKernels[rows - 1];
  const int threads = threads_for(n, k);
  if (threads == 1) return kernel(gt.data(), w, k, 0, n, gx);
  // Each thread sums its share of w's rows into its own gx, added up after.
  std::vector<std::vector<float>> partial(threads, std::vector<float>(rows * k, 0.0f));
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const auto [begin, end] = share(n, threads, t, kRowBlock);
    kernel(gt.data(), w, k, begin, end, partial[t].data());
  }
  for (const std::vector<float>& p : partial)
    for (Index i = 0; i < rows * k; ++i) gx[i] += p[i];
}

}  // namespace slv::detail
