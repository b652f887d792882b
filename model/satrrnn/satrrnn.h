// SATrRNN: the spatial-attention transformer RNN of the paper (Fig. 2-a), in
// the order of the figure. Each stage works on N frames at once where it can
// (everything but the LSTM is per frame), so training runs the encoders,
// transformer, heads and decoder over all time steps of a batch in one call
// and only the LSTM step by step.
//
//   (i-a)  image encoder        image [N,3,64,64]          -> features [N,6,58,58]
//   (i-b/c) point encoders      two masked images          -> points [N,6,2] in [0,1]
//   (ii)   tokens + transformer points, joints [N,8]       -> [N,140]
//          LSTM (3 layers)      [B,140] + context [B,100]  -> h [B,100]
//          heads (Linears 3, 4) h                          -> next points [N,6,2], joints [N,8]
//   (iii)  decoder              next points x features     -> next image [N,3,64,64]
#pragma once

#include <array>
#include <string>
#include <vector>

#include "nn/layers.h"
#include "satrrnn/config.h"

namespace slv {

class Satrrnn {
 public:
  Satrrnn(ParameterStore& store, const SatrrnnConfig& config, Rng& rng,
          const std::string& prefix = "satrrnn.");
  const SatrrnnConfig& config() const { return config_; }

  // (i-b/c): the attention points of two masked images, [N, 6, 2] in [0, 1]:
  // encoder (i-b)'s 3 points, then (i-c)'s.
  Var extract_points(const Var& mask_b, const Var& mask_c) const;
  // (i-a): the feature map [N, 6, 58, 58]; only the image decoder reads it, so
  // a step that predicts no image skips it.
  Var extract_features(const Var& image) const;
  // (ii) tokens + transformer: points [N, 6, 2], joints [N, 8] -> [N, 140]. Token 0 is the
  // joints, tokens 1..6 the points in extract_points' order. `attention`, when given, receives
  // each transformer layer's softmax weights [N, heads, 7, 7] (for analysis; no other effect).
  Var attend(const Var& points, const Var& joints, std::vector<Tensor>* attention = nullptr) const;
  Var recur(const Var& attended, const Var& context, std::vector<ops::LstmState>& state) const;
  Var predict_points(const Var& h) const;  // [N, 6, 2]
  Var predict_joints(const Var& h) const;  // [N, 8]
  Var decode(const Var& points, const Var& features) const;

  std::vector<ops::LstmState> initial_state(Index batch) const { return lstm_.zero_state(batch); }

 private:
  SatrrnnConfig config_;
  std::array<nn::Conv, 3> image_encoder_;
  std::array<std::array<nn::Conv, 3>, 2> point_encoders_;
  nn::Linear joint_token_, point_token_;  // Linears 1, 2
  std::vector<nn::TransformerLayer> transformer_;
  nn::LstmStack lstm_;
  nn::Linear point_head_, joint_head_;  // Linears 3, 4
  std::array<nn::Conv, 3> decoder_;
};

}  // namespace slv
