// A direct convolution kernel for the gather direction (see ops_conv.cpp):
//   dst[o, i, j] (+)= sum over c, a, b of w[o, (c, a, b)] * src[c, i + a, j + b]
// for a valid k x k window, stride 1. Blocks of 8 output channels by one vector
// of output columns (simd.h: 4, 8 or 16) accumulate in registers over all taps,
// so the image is read straight from its rows: no im2col copy and no GEMM
// packing, which took over half of a control step's time with the few channels
// these encoders have.
#pragma once

#include <vector>

#include "autodiff/tensor.h"

namespace slv::detail {

class DirectConv {
 public:
  // weight [out_channels, channels * kernel * kernel], row-major; packed once.
  DirectConv(const float* weight, Index out_channels, Index channels, Index kernel);

  // The kernel needs output rows at least one vector (kVecWidth) wide.
  static bool applies(Index out_width);

  // src [channels, height, width] -> dst [out_channels, height - kernel + 1,
  // width - kernel + 1], overwritten or, with `accumulate`, added to.
  void apply(const float* src, Index height, Index width, float* dst, bool accumulate) const;

 private:
  Index out_channels_, channels_, kernel_;
  std::vector<float> packed_;  // [out_channels / 8 blocks][channels * k * k][8]
};

}  // namespace slv::detail
