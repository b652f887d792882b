// SATrRNN architecture (the paper's Table I). Fields marked "open" are
// choices the paper leaves unstated; the value and the reason are given.
#pragma once

#include <array>

#include "autodiff/tensor.h"

namespace slv {

struct SatrrnnConfig {
  Index image_size = 64;  // input and predicted image, square, 3 channels
  Index joints = 8;       // 7 Panda joints + gripper
  Index kernel = 3;       // every convolution: k3, stride 1, no padding
  std::array<Index, 3> image_channels = {18, 36, 6};  // (i-a) -> 58x58x6 feature map
  std::array<Index, 3> point_channels = {9, 18, 3};   // (i-b), (i-c) -> 3 points each
  // open: leaky ReLU slope. EIPL's SARNN uses 0.3 (since 2023-12-18).
  float leaky_slope = 0.3f;
  // open: spatial-softmax temperature (divides the logits). EIPL's SARNN default.
  float temperature = 1e-4f;
  // open: Gaussian heatmap width, exp(-d^2 / heatmap_size) on the [0,1] grid. EIPL's default.
  float heatmap_size = 0.1f;
  Index token_width = 20;  // Linears 1 and 2
  int transformer_layers = 4;
  int transformer_heads = 4;  // head width 5
  // open: transformer feed-forward width; 4x the token width as in "Attention is all you need".
  Index feed_forward = 80;
  Index lstm_hidden = 100;
  int lstm_layers = 3;
  // Width of the SLV's projection into the LSTM input (Linears 5-7, hid=100).
  Index context_width = 100;

  Index points() const { return point_channels[2] * 2; }                // 6 attention points in all
  Index feature_size() const { return image_size - 3 * (kernel - 1); }  // 58
  Index tokens() const { return points() + 1; }  // 6 point tokens + 1 joint token
};

}  // namespace slv
