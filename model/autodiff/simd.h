// 16 floats as one value for the hand-blocked kernels (conv_direct.cpp,
// skinny_gemm.cpp). GCC and Clang map it to one AVX-512 register, or to two or
// four narrower ones, without intrinsics; unaligned loads and stores go
// through memcpy, which compiles to one vector move.
#pragma once

#include <cstring>

namespace slv::detail {

constexpr int kVecWidth = 16;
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
