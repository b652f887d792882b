// Layers: small structs that register their weights in a ParameterStore and
// apply the autodiff ops in forward(). Weights are Xavier-uniform with zero
// biases (EIPL's "TensorFlow-like" initialisation) unless a layer says otherwise.
#pragma once

#include <string>
#include <vector>

#include "autodiff/ops.h"
#include "nn/parameters.h"

namespace slv::nn {

// What follows a linear or convolution layer.
struct Activation {
  bool layer_norm = false;  // normalise the layer's output (linear layers only)
  bool leaky = false;       // then leaky ReLU with this slope
  float slope = 0.3f;
};

struct Linear {
  Var weight, bias;           // [out, in], [out]
  Var norm_gamma, norm_beta;  // [out] when activation.layer_norm
  Activation activation;
  Linear() = default;
  Linear(ParameterStore& store, const std::string& name, Index in, Index out, Activation activation,
         Rng& rng);
  Var forward(const Var& x) const;
};

// A stack of linear layers of the given widths, each with the same activation.
struct Mlp {
  std::vector<Linear> layers;
  Mlp() = default;
  Mlp(ParameterStore& store, const std::string& name, Index in, const std::vector<Index>& widths,
      Activation activation, Rng& rng);
  Var forward(Var x) const;
};

// k x k, stride 1, no padding; transposed = ConvTranspose2d (weight [in, out, k, k]).
struct Conv {
  Var weight, bias;
  bool transposed = false;
  Activation activation;
  Conv() = default;
  Conv(ParameterStore& store, const std::string& name, Index in, Index out, Index kernel,
       bool transposed, Activation activation, Rng& rng);
  Var forward(const Var& x) const;
};

// Post-norm transformer encoder layer (PyTorch's nn.TransformerEncoderLayer
// with norm_first = false, no dropout): x = LN(x + SelfAttention(x)),
// x = LN(x + W2 act(W1 x)).
struct TransformerLayer {
  ops::AttentionWeights attention;
  Var norm1_gamma, norm1_beta, norm2_gamma, norm2_beta;
  Linear ff_in, ff_out;
  TransformerLayer() = default;
  TransformerLayer(ParameterStore& store, const std::string& name, Index width, int heads,
                   Index ff_width, float slope, Rng& rng);
  // `probabilities`, when given, receives the self-attention's softmax weights [N, heads, T, T]
  // (row i: how token i attends to each token); the output is the same either way.
  Var forward(const Var& x, Tensor* probabilities = nullptr) const;
};

// Stacked layer-normalised LSTM cells; layer l > 0 reads layer l-1's h.
struct LstmStack {
  std::vector<ops::LstmWeights> layers;
  Index hidden = 0;
  LstmStack() = default;
  LstmStack(ParameterStore& store, const std::string& name, Index in, Index hidden, int layers,
            Rng& rng);
  // One time step for every layer; `state` holds one (h, c) per layer and is
  // replaced by the new one. Returns the top layer's h.
  Var step(const Var& x, std::vector<ops::LstmState>& state) const;
  std::vector<ops::LstmState> zero_state(Index batch) const;
};

}  // namespace slv::nn
