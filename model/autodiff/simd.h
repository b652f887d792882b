// One vector of floats for the hand-blocked kernels (conv_direct.cpp, skinny_gemm.cpp), as wide
// as the target's vector registers: 16 with AVX-512, 8 with AVX and AVX2, 4 otherwise (SSE,
// NEON). GCC and Clang map it to one register without intrinsics; unaligned loads and stores go
// through memcpy, which compiles to one vector move. A vector wider than the registers would be
// split by the compiler, which then keeps the kernels' accumulators in memory: with 16 floats on
// an AVX2 machine the direct convolution ran at 1.6 GFLOP/s instead of 25 (docs/benchmarks.md).
#pragma once

#include <cstring>

namespace slv::detail {

#if defined(__AVX512F__)
constexpr int kVecWidth = 16;
constexpr int kVecRegisters = 32;
#elif defined(__AVX__)
constexpr int kVecWidth = 8;
constexpr int kVecRegisters = 16;
#else
constexpr int kVecWidth = 4;
constexpr int kVecRegisters = 16;  // SSE's xmm0-15 (NEON has 32; 16 is the safe count)
#endif

using Vec = float __attribute__((vector_size(kVecWidth * sizeof(float))));

inline Vec load(const float* p) {
  Vec v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

inline void store(float* p, const Vec& v) {
  std::memcpy(p, &v, sizeof v);
}

inline float horizontal_sum(const Vec& v) {
  float s = 0.0f;
  for (int i = 0; i < kVecWidth; ++i) s += v[i];
  return s;
}

}  // namespace slv::detail
