#include "autodiff/conv_direct.h"

#include <algorithm>
#include <stdexcept>
#include <utility>

#include "autodiff/simd.h"

namespace slv::detail {
namespace {

constexpr Index kChannelBlock = 8;         // output channels per register block
constexpr Index kColumnBlock = kVecWidth;  // output columns per register block: one vector

// Output channels are split into blocks of at most 8, as even as possible
// (18 = 6 + 6 + 6, not 8 + 8 + 2), so that no block is nearly empty.
Index channel_blocks(Index out_channels) {
  return (out_channels + kChannelBlock - 1) / kChannelBlock;
}
Index block_first(Index out_channels, Index block) {
  return out_channels * block / channel_blocks(out_channels);
}

// Weights [O, C*k*k] regrouped as [blocks][C*k*k][8], lanes past a block's
// channels zero, so the inner loop reads the weights of one tap from one place.
std::vector<float> pack_weights(const float* w, Index out_channels, Index taps) {
  const Index blocks = channel_blocks(out_channels);
  std::vector<float> packed(blocks * taps * kChannelBlock, 0.0f);
  for (Index block = 0; block < blocks; ++block) {
    for (Index o = block_first(out_channels, block); o < block_first(out_channels, block + 1);
         ++o) {
      const Index lane = o - block_first(out_channels, block);
      for (Index t = 0; t < taps; ++t)
        packed[(block * taps + t) * kChannelBlock + lane] = w[o * taps + t];
    }
  }
  return packed;
}

// Output rows per register block: as many as keep Rows x Count accumulators
// within half the vector registers (16 of AVX-512's 32, 8 of AVX2's 16), so
// that a block with few channels still does several FMAs per weight loaded
// and the loaded row and weights keep registers of their own.
constexpr int kMaxRowBlock = 8;
constexpr int kAccumulators = kVecRegisters / 2;
constexpr int rows_for(int count) {
  return std::clamp(kAccumulators / count, 1, kMaxRowBlock);
}

using Accumulators = Vec[kMaxRowBlock][kChannelBlock];

// One register block: `Rows` output rows from `i`, columns [j, j + kVecWidth),
// `Count` channels whose packed weights start at `wp`. The accumulators stay
// in registers over every tap, and each weight loaded serves every row.
template <int Rows, int Count>
void conv_block(const float* src, Index channels, Index height, Index width, Index kernel,
                const float* wp, Index i, Index j, Accumulators& acc) {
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
                             Accumulators&);

// The kernel for `count` channels and its row block, or for a single row.
BlockKernel kernel_for(int count, bool single_row) {
  static constexpr BlockKernel full[kChannelBlock] = {
      conv_block<rows_for(1), 1>, conv_block<rows_for(2), 2>, conv_block<rows_for(3), 3>,
      conv_block<rows_for(4), 4>, conv_block<rows_for(5), 5>, conv_block<rows_for(6), 6>,
      conv_block<rows_for(7), 7>, conv_block<rows_for(8), 8>};
  static constexpr BlockKernel single[kChannelBlock] = {
      conv_block<1, 1>, conv_block<1, 2>, conv_block<1, 3>, conv_block<1, 4>,
      conv_block<1, 5>, conv_block<1, 6>, conv_block<1, 7>, conv_block<1, 8>};
  return (single_row ? single : full)[count - 1];
}

// The weight gradient's register block: `Count` output channels from `o0` by the K taps of
// kernel row `a` of source channel `c`, each tap's sum one vector over the columns. Columns run in
// whole vectors from the left; a last, partial vector ends at the right edge and is masked to the
// columns no earlier vector took.
template <int K, int Count>
void weight_block(const float* grad, const float* src, Index channels, Index height, Index width,
                  Index o0, float* out) {
  const Index oh = height - K + 1, ow = width - K + 1, plane = oh * ow, taps = channels * K * K;
  const Index whole = ow / kVecWidth * kVecWidth, tail = ow - kVecWidth;
  Vec keep;  // 1 in the partial vector's columns past the whole vectors, else 0
  for (int l = 0; l < kVecWidth; ++l) keep[l] = tail + l >= whole ? 1.0f : 0.0f;
  for (Index c = 0; c < channels; ++c) {
    for (Index a = 0; a < K; ++a) {
      Vec sum[Count][K] = {};
      const auto columns = [&](const float* x, const float* g, Index j, bool masked) {
        Vec xv[K];
        for (int b = 0; b < K; ++b) xv[b] = load(x + j + b);
        for (int o = 0; o < Count; ++o) {
          Vec gv = load(g + o * plane + j);
          if (masked) gv *= keep;
          for (int b = 0; b < K; ++b) sum[o][b] += gv * xv[b];
        }
      };
      for (Index i = 0; i < oh; ++i) {
        const float* x = src + (c * height + i + a) * width;
        const float* g = grad + o0 * plane + i * ow;
        for (Index j = 0; j < whole; j += kVecWidth) columns(x, g, j, false);
        if (whole < ow) columns(x, g, tail, true);
      }
      for (int o = 0; o < Count; ++o)
        for (int b = 0; b < K; ++b)
          out[(o0 + o) * taps + (c * K + a) * K + b] += horizontal_sum(sum[o][b]);
    }
  }
}

// Channels per weight-gradient block: Count x K accumulators, K source vectors and one gradient
// vector within the vector registers, at most 8.
constexpr int weight_count_for(int k) {
  return std::clamp((kVecRegisters - k - 1) / k, 1, int(kChannelBlock));
}

using WeightKernel = void (*)(const float*, const float*, Index, Index, Index, Index, float*);

template <int K, int... Counts>
WeightKernel weight_kernel_for(int count, std::integer_sequence<int, Counts...>) {
  static constexpr WeightKernel kernels[] = {weight_block<K, Counts + 1>...};
  return kernels[count - 1];
}

template <int K>
void weight_gradient(const float* grad, const float* src, Index out_channels, Index channels,
                     Index height, Index width, float* out) {
  constexpr int most = weight_count_for(K);
  const Index blocks = (out_channels + most - 1) / most;
  for (Index block = 0; block < blocks; ++block) {
    // As even as possible, as the forward's blocks.
    const Index first = out_channels * block / blocks, last = out_channels * (block + 1) / blocks;
    weight_kernel_for<K>(int(last - first), std::make_integer_sequence<int, most>{})(
        grad, src, channels, height, width, first, out);
  }
}

}  // namespace

bool weight_gradient_applies(Index out_width, Index kernel) {
  return out_width >= kVecWidth && kernel >= 1 && kernel <= 5;
}

void accumulate_weight_gradient(const float* grad, const float* src, Index out_channels,
                                Index channels, Index height, Index width, Index kernel,
                                float* out) {
  switch (kernel) {
    case 1:
      return weight_gradient<1>(grad, src, out_channels, channels, height, width, out);
    case 2:
      return weight_gradient<2>(grad, src, out_channels, channels, height, width, out);
    case 3:
      return weight_gradient<3>(grad, src, out_channels, channels, height, width, out);
    case 4:
      return weight_gradient<4>(grad, src, out_channels, channels, height, width, out);
    case 5:
      return weight_gradient<5>(grad, src, out_channels, channels, height, width, out);
  }
  throw std::logic_error("accumulate_weight_gradient: no kernel for this size");
}

DirectConv::DirectConv(const float* weight, Index out_channels, Index channels, Index kernel)
    : out_channels_(out_channels),
      channels_(channels),
      kernel_(kernel),
      packed_(pack_weights(weight, out_channels, channels * kernel * kernel)) {}

bool DirectConv::applies(Index out_width) {
  return out_width >= kColumnBlock;
}

void DirectConv::apply(const float* src, Index height, Index width, float* dst,
                       bool accumulate) const {
  const Index oh = height - kernel_ + 1, ow = width - kernel_ + 1;
  const Index taps = channels_ * kernel_ * kernel_;
  Accumulators acc;
  for (Index block = 0; block < channel_blocks(out_channels_); ++block) {
    const Index first = block_first(out_channels_, block);
    const int count = static_cast<int>(block_first(out_channels_, block + 1) - first);
    const float* block_weights = packed_.data() + block * taps * kChannelBlock;
    const Index row_block = rows_for(count);
    for (Index i = 0; i < oh;) {
      // Whole row blocks, then the rows left over one at a time.
      const Index rows = oh - i >= row_block ? row_block : 1;
      const BlockKernel kernel = kernel_for(count, rows == 1);
      // Column blocks from the left; the last one ends at the right edge and
      // may overlap its neighbour, whose overlapping columns it skips.
      for (Index j = 0; j < ow; j += kColumnBlock) {
        const Index start = std::min(j, ow - kColumnBlock), skip = j - start;
        kernel(src, channels_, height, width, kernel_, block_weights, i, start, acc);
        for (Index r = 0; r < rows; ++r) {
          for (Index o = 0; o < count; ++o) {
            float* out = dst + ((first + o) * oh + i + r) * ow + start;
            for (Index jj = skip; jj < kColumnBlock; ++jj)
              out[jj] = accumulate ? out[jj] + acc[r][o][jj] : acc[r][o][jj];
          }
        }
      }
      i += rows;
    }
  }
}

}  // namespace slv::detail
