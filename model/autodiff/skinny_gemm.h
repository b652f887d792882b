// Products of a few rows (a handful of tokens, one control step) with a large
// weight matrix w [n, k], row-major as Linear stores it:
//   forward   y  = x w^T   (x [rows, k], y [rows, n])
//   backward  gx += g w    (g [rows, n], gx [rows, k])
// With so few rows Eigen's GEMM spends more time copying w into its packed
// layout than multiplying (measured: packing was 35 % of an error regression
// through an RWKV of RWKV-4-169M's shape). These kernels read w once, straight
// from its rows, with the few rows' accumulators in registers, and split w
// between the OpenMP threads.
#pragma once

#include "autodiff/tensor.h"

namespace slv::detail {

constexpr Index kSkinnyMaxRows = 16;

// Whether x [rows, k] times w [n, k] should take these kernels: few rows and a
// w too large for the caches (from 256k weights, 1 MiB). Smaller weights stay
// in cache, where Eigen's packing is cheap and its GEMM was faster (measured
// on the default model's 128-wide RWKV: ER 12.3 ms with Eigen, 17.1 with these).
bool use_skinny(Index rows, Index n, Index k);

// y [rows, n] = x [rows, k] * w [n, k]^T; rows <= kSkinnyMaxRows.
void skinny_times_transposed(const float* x, Index rows, const float* w, Index n, Index k,
                             float* y);

// gx [rows, k] += g [rows, n] * w [n, k]; rows <= kSkinnyMaxRows.
void skinny_times_add(const float* g, Index rows, const float* w, Index n, Index k, float* gx);

}  // namespace slv::detail
