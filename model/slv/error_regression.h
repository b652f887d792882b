// Error regression (the paper's §III-B): before a task starts, search the SLV
// that best explains the first camera frame and the instruction, with every
// weight fixed:
//
//   L_ER = mean((p_enc(0) - p_dec(1))^2) + L_dsc(instruction | slv)
//
// p_enc(0): the attention points the encoders extract from the first frame;
// p_dec(1): the points the first SATrRNN step predicts from that frame, the
// initial joints and the SLV; L_dsc: the RWKV's reconstruction loss of the
// instruction under the SLV. The SLV starts at zero and takes `iterations`
// RAdam steps. Only the SLV gets a gradient: every weight is frozen for the
// duration, so no op computes a weight gradient.
//
// Beyond the paper, the regression can also run from further starting SLVs
// (ErOptions::starts, in a trained bundle each task's mean training SLV) and
// keep the run that ends with the lowest L_ER: from zero alone, ten steps
// settle in whichever task's basin is nearest, whatever the instruction
// (docs/tuning.md).
#pragma once

#include <vector>

#include "slv/joint_model.h"

namespace slv {

struct ErOptions {
  int iterations = 10;  // the paper's value
  // Chosen on the learning proof (tests/slv/test_learning.cpp, docs/model.md).
  double learning_rate = 0.05;
  // Beyond the paper: the SLV's gradient is scaled down to this norm when it
  // is larger (0 turns it off). RAdam's first five steps are plain momentum
  // steps, lr times the gradient, and at SLV = 0, where behaviours meet, the
  // gradient was 30x larger than one step later: unclipped, the first step
  // overshot and the rest could not return.
  double max_gradient_norm = 1.0;
  int max_decoded_tokens = 32;  // bound on the greedy decoding of the result
  // Starting SLVs besides zero, each of the model's SLV size; empty is the
  // paper's regression, from zero only. Not used with 0 iterations: no
  // regression leaves the SLV at zero.
  std::vector<std::vector<float>> starts;
  // Beyond the paper: each token's cross-entropy counts at most this much (0 turns it off).
  double token_loss_cap = 0;
};

struct ErInput {
  Tensor image, mask_b, mask_c;  // [3, S, S], normalised
  Tensor joints;                 // [joints], normalised
  std::vector<int> instruction;  // token ids, without BOS/EOS
};

struct ErResult {
  Tensor slv;  // [dim]
  // Of the run kept: L_ER before each update, then after the last, and its two terms likewise.
  std::vector<float> losses;
  std::vector<float> point_losses, language_losses;
  // The final L_ER of the run from each start, zero's first; `start` indexes the one kept.
  std::vector<float> start_losses;
  int start = 0;
  Tensor encoded_points;     // p_enc(0) [6, 2] in [0, 1]
  std::vector<int> decoded;  // the instruction read back from the SLV (greedy)
  double encode_ms = 0, regress_ms = 0, decode_ms = 0;
};

// Takes the model mutable only to freeze its weights for the call; their
// values and frozen flags are as before when it returns.
ErResult error_regression(JointModel& model, const ErInput& input, const ErOptions& options);

// Greedy RWKV decoding from BOS under `slv` [dim] until EOS or `max_tokens`.
std::vector<int> decode_instruction(const JointModel& model, const Tensor& slv, int max_tokens);

}  // namespace slv
