#include "autodiff/conv_direct.h"

#include <algorithm>

#include "autodiff/simd.h"

namespace slv::detail {
namespace {

constexpr Index kChannelBlock = 8;  // output channels per register block
constexpr Index kColumnBlock = kVecWidth;  // output columns per register block: one vector

// Weights [O, C*k*k] regrouped as [O/8 blocks][C*k*k][8], the last block
// padded with zero channels, so the inner loop reads the 8 weights of one tap
// from one place.
std::vector<float> pack_weights(const float* w, Index out_channels, Index taps) {
  const Index blocks = (out_channels + kChannelBlock - 1) / kChannelBlock;
  std::vector<float> packed(blocks * taps * kChannelBlock, 0.0f);
  for (Index o = 0; o < out_channels; ++o) {
    const Index block = o / kChannelBlock, lane = o % kChannelBlock;
    for (Index t = 0; t < taps; ++t)
      packed[(block * taps + t) * kChannelBlock + lane] = w[o * taps + t];
  }
  return packed;
}

constexpr int kRowBlock = 2;  // output rows per register block

// One register block: `Rows` output rows from `i`, columns [j, j + 16),
// `Count` channels whose packed weights start at `wp`. The Rows x Count
// accumulators stay in registers over every tap, and each weight loaded serves
// every row. Count is a template argument so that a layer with 3 or 9 output
// channels does not compute 5 or 7 padding channels.
template <int Rows, int Count>
void conv_block(const float* src, Index channels, Index height, Index width, Index kernel,
                const float* wp, Index i, Index j, Vec acc[kRowBlock][kChannelBlock]) {
  Vec sum[Rows][Count] = {};  // local, so that stores to acc cannot alias the loads
  for (Index c = 0; c < channels; ++c) {
    for (Index a = 0; a < kernel; ++a) {
      const float* row = src + (c * height + i + a) * width + j;
      for (Index b = 0; b < kernel; ++b, wp += kChannelBlock) {
        for (int r = 0; r < Rows; ++r) {
          const Vec x = load(row + r * width + b);
          for (int o = 0; o < Count; ++o) sum[r][o] += wp[o] * x;
        }
      }
    }
  }
  for (int r = 0; r < Rows; ++r)
    for (int o = 0; o < Count; ++o) acc[r][o] = sum[r][o];
}

using BlockKernel = void (*)(const float*, Index, Index, Index, Index, const float*, Index, Index,
                             Vec (*)[kChannelBlock]);
template <int Rows>
constexpr BlockKernel kernels_for(int count) {
  constexpr BlockKernel table[kChannelBlock] = {
      conv_block<Rows, 1>, conv_block<Rows, 2>, conv_block<Rows, 3>, conv_block<Rows, 4>,
      conv_block<Rows, 5>, conv_block<Rows, 6>, conv_block<Rows, 7>, conv_block<Rows, 8>};
  return table[count - 1];
}

}  // namespace

DirectConv::DirectConv(const float* weight, Index out_channels, Index channels, Index kernel)
    : out_channels_(out_channels),
      channels_(channels),
      kernel_(kernel),
      packed_(pack_weights(weight, out_channels, channels * kernel * kernel)) {}

bool DirectConv::applies(Index out_width) { return out_width >= kColumnBlock; }

void DirectConv::apply(const float* src, Index height, Index width, float* dst,
                       bool accumulate) const {
  const Index oh = height - kernel_ + 1, ow = width - kernel_ + 1;
  const Index taps = channels_ * kernel_ * kernel_;
  const Index blocks = (out_channels_ + kChannelBlock - 1) / kChannelBlock;
  Vec acc[kRowBlock][kChannelBlock];
  for (Index block = 0; block < blocks; ++block) {
    const Index first = block * kChannelBlock;
    const Index count = std::min(kChannelBlock, out_channels_ - first);
    const float* block_weights = packed_.data() + block * taps * kChannelBlock;
    const BlockKernel pair = kernels_for<2>(count), single = kernels_for<1>(count);
    for (Index i = 0; i < oh; i += kRowBlock) {
      const Index rows = std::min<Index>(kRowBlock, oh - i);
      // Column blocks from the left; the last one ends at the right edge and
      // may overlap its neighbour, whose overlapping columns it skips.
      for (Index j = 0; j < ow; j += kColumnBlock) {
        const Index start = std::min(j, ow - kColumnBlock), skip = j - start;
        (rows == 2 ? pair : single)(src, channels_, height, width, kernel_, block_weights, i,
                                    start, acc);
        for (Index r = 0; r < rows; ++r) {
          for (Index o = 0; o < count; ++o) {
            float* out = dst + ((first + o) * oh + i + r) * ow + start;
            for (Index jj = skip; jj < kColumnBlock; ++jj)
              out[jj] = accumulate ? out[jj] + acc[r][o][jj] : acc[r][o][jj];
          }
        }
      }
    }
  }
}

}  // namespace slv::detail
