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

// The weight gradient of the same gather, accumulated:
//   out[o, (c, a, b)] += sum over i, j of grad[o, i, j] * src[c, i + a, j + b]
// with grad [out_channels, height - k + 1, width - k + 1], src [channels, height, width] and out
// row-major [out_channels, channels * k * k]. Blocks of output channels by the k taps of one
// kernel row accumulate one vector of columns each over the whole image, then sum across the
// vector: the im2col copy and the GEMM (whose packing of the gradient took a quarter of its
// time) are gone. Applies to k from 1 to 5 and output rows at least one vector wide.
bool weight_gradient_applies(Index out_width, Index kernel);
void accumulate_weight_gradient(const float* grad, const float* src, Index out_channels,
                                Index channels, Index height, Index width, Index kernel,
                                float* out);

}  // namespace slv::detail
