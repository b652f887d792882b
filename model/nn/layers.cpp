#include "nn/layers.h"

#include <Eigen/QR>

namespace slv::nn {
namespace {

Var add_param(ParameterStore& store, const std::string& name, Tensor value) {
  return store.add(name, std::move(value)).var();
}

Var apply(const Activation& a, Var y, const Var& gamma, const Var& beta) {
  if (a.layer_norm) y = ops::layer_norm(y, gamma, beta);
  if (a.leaky) y = ops::leaky_relu(y, a.slope);
  return y;
}

// A [rows, cols] matrix with orthonormal columns (or rows, whichever are
// fewer), as PyTorch's nn.init.orthogonal_ gives: the Q of a Gaussian's QR.
Tensor orthogonal(Index rows, Index cols, Rng& rng) {
  const bool tall = rows >= cols;
  const Tensor gaussian = normal({tall ? rows : cols, tall ? cols : rows}, 1.0f, rng);
  const Eigen::MatrixXf a = gaussian.matrix(gaussian.shape[0], gaussian.shape[1]);
  Eigen::HouseholderQR<Eigen::MatrixXf> qr(a);
  Eigen::MatrixXf q = qr.householderQ() * Eigen::MatrixXf::Identity(a.rows(), a.cols());
  // Sign fix so the distribution is uniform over orthogonal matrices.
  const Eigen::VectorXf d = qr.matrixQR().diagonal();
  for (Index j = 0; j < q.cols(); ++j) {
    if (d[j] < 0) q.col(j) *= -1.0f;
  }
  Tensor out({rows, cols});
  if (tall) {
    out.matrix(rows, cols) = q;
  } else {
    out.matrix(rows, cols) = q.transpose();
  }
  return out;
}

}  // namespace

Linear::Linear(ParameterStore& store, const std::string& name, Index in, Index out, Activation act,
               Rng& rng)
    : activation(act) {
  weight = add_param(store, name + ".weight", xavier_uniform({out, in}, in, out, rng));
  bias = add_param(store, name + ".bias", Tensor({out}));
  if (act.layer_norm) {
    norm_gamma = add_param(store, name + ".norm.weight", Tensor::full({out}, 1.0f));
    norm_beta = add_param(store, name + ".norm.bias", Tensor({out}));
  }
}

Var Linear::forward(const Var& x) const {
  return apply(activation, ops::linear(x, weight, bias), norm_gamma, norm_beta);
}

Mlp::Mlp(ParameterStore& store, const std::string& name, Index in, const std::vector<Index>& widths,
         Activation activation, Rng& rng) {
  for (size_t i = 0; i < widths.size(); ++i) {
    layers.emplace_back(store, name + "." + std::to_string(i), i == 0 ? in : widths[i - 1],
                        widths[i], activation, rng);
  }
}

Var Mlp::forward(Var x) const {
  for (const Linear& l : layers) x = l.forward(x);
  return x;
}

Conv::Conv(ParameterStore& store, const std::string& name, Index in, Index out, Index kernel,
           bool transposed_, Activation act, Rng& rng)
    : transposed(transposed_), activation(act) {
  // PyTorch's fans: in*k*k and out*k*k for both kinds of convolution.
  const Index kk = kernel * kernel;
  const Shape shape = transposed ? Shape{in, out, kernel, kernel} : Shape{out, in, kernel, kernel};
  weight = add_param(store, name + ".weight", xavier_uniform(shape, in * kk, out * kk, rng));
  bias = add_param(store, name + ".bias", Tensor({out}));
}

Var Conv::forward(const Var& x) const {
  Var y = transposed ? ops::conv_transpose2d(x, weight, bias) : ops::conv2d(x, weight, bias);
  return activation.leaky ? ops::leaky_relu(y, activation.slope) : y;
}

TransformerLayer::TransformerLayer(ParameterStore& store, const std::string& name, Index width,
                                   int heads, Index ff_width, float slope, Rng& rng) {
  attention.heads = heads;
  attention.w_qkv = add_param(store, name + ".attn.in_proj.weight",
                              xavier_uniform({3 * width, width}, width, width, rng));
  attention.b_qkv = add_param(store, name + ".attn.in_proj.bias", Tensor({3 * width}));
  attention.w_out = add_param(store, name + ".attn.out_proj.weight",
                              xavier_uniform({width, width}, width, width, rng));
  attention.b_out = add_param(store, name + ".attn.out_proj.bias", Tensor({width}));
  norm1_gamma = add_param(store, name + ".norm1.weight", Tensor::full({width}, 1.0f));
  norm1_beta = add_param(store, name + ".norm1.bias", Tensor({width}));
  norm2_gamma = add_param(store, name + ".norm2.weight", Tensor::full({width}, 1.0f));
  norm2_beta = add_param(store, name + ".norm2.bias", Tensor({width}));
  ff_in = Linear(store, name + ".ff_in", width, ff_width, Activation{false, true, slope}, rng);
  ff_out = Linear(store, name + ".ff_out", ff_width, width, Activation{}, rng);
}

Var TransformerLayer::forward(const Var& x, Tensor* probabilities) const {
  const Var attended = ops::layer_norm(
      ops::add(x, ops::self_attention(x, attention, probabilities)), norm1_gamma, norm1_beta);
  return ops::layer_norm(ops::add(attended, ff_out.forward(ff_in.forward(attended))), norm2_gamma,
                         norm2_beta);
}

LstmStack::LstmStack(ParameterStore& store, const std::string& name, Index in, Index hidden_,
                     int count, Rng& rng)
    : hidden(hidden_) {
  const Index gates = 4 * hidden;
  for (int l = 0; l < count; ++l) {
    const std::string p = name + "." + std::to_string(l);
    const Index input = l == 0 ? in : hidden;
    ops::LstmWeights w;
    // EIPL: Xavier-uniform input weights, orthogonal recurrent weights, zero biases.
    w.w_ih = add_param(store, p + ".weight_ih", xavier_uniform({gates, input}, input, gates, rng));
    w.w_hh = add_param(store, p + ".weight_hh", orthogonal(gates, hidden, rng));
    w.bias = add_param(store, p + ".bias", Tensor({gates}));
    w.ln_ih_gamma = add_param(store, p + ".norm_ih.weight", Tensor::full({gates}, 1.0f));
    w.ln_ih_beta = add_param(store, p + ".norm_ih.bias", Tensor({gates}));
    w.ln_hh_gamma = add_param(store, p + ".norm_hh.weight", Tensor::full({gates}, 1.0f));
    w.ln_hh_beta = add_param(store, p + ".norm_hh.bias", Tensor({gates}));
    w.ln_cell_gamma = add_param(store, p + ".norm_cell.weight", Tensor::full({hidden}, 1.0f));
    w.ln_cell_beta = add_param(store, p + ".norm_cell.bias", Tensor({hidden}));
    layers.push_back(w);
  }
}

Var LstmStack::step(const Var& x, std::vector<ops::LstmState>& state) const {
  Var input = x;
  for (size_t l = 0; l < layers.size(); ++l) {
    state[l] = ops::lstm_cell(input, state[l], layers[l]);
    input = state[l].h;
  }
  return input;
}

std::vector<ops::LstmState> LstmStack::zero_state(Index batch) const {
  std::vector<ops::LstmState> state;
  for (size_t l = 0; l < layers.size(); ++l) {
    state.push_back({Var(Tensor({batch, hidden})), Var(Tensor({batch, hidden}))});
  }
  return state;
}

}  // namespace slv::nn
