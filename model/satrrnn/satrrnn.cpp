#include "satrrnn/satrrnn.h"

namespace slv {
namespace {

// Three convolutions, leaky ReLU after each (SARNN applies it after the last
// one too, before the spatial softmax or as the decoder's output).
std::array<nn::Conv, 3> conv_stack(ParameterStore& store, const std::string& name, Index in,
                                   const std::array<Index, 3>& channels, Index kernel,
                                   bool transposed, float slope, Rng& rng) {
  std::array<nn::Conv, 3> convs;
  for (int i = 0; i < 3; ++i) {
    convs[i] = nn::Conv(store, name + "." + std::to_string(i), i == 0 ? in : channels[i - 1],
                        channels[i], kernel, transposed, nn::Activation{false, true, slope}, rng);
  }
  return convs;
}

Var run(const std::array<nn::Conv, 3>& convs, Var x) {
  for (const nn::Conv& c : convs) x = c.forward(x);
  return x;
}

}  // namespace

Satrrnn::Satrrnn(ParameterStore& store, const SatrrnnConfig& c, Rng& rng, const std::string& p)
    : config_(c) {
  const float slope = c.leaky_slope;
  // Hidden linear layers: layer norm, then leaky ReLU (Table I's notes). The
  // two output heads keep leaky ReLU but no layer norm, which would pin
  // their outputs to zero mean and unit variance.
  const nn::Activation hidden{true, true, slope}, head{false, true, slope};
  image_encoder_ =
      conv_stack(store, p + "image_encoder", 3, c.image_channels, c.kernel, false, slope, rng);
  for (int e = 0; e < 2; ++e) {
    point_encoders_[e] = conv_stack(store, p + "point_encoder_" + std::to_string(e), 3,
                                    c.point_channels, c.kernel, false, slope, rng);
  }
  joint_token_ = nn::Linear(store, p + "joint_token", c.joints, c.token_width, hidden, rng);
  point_token_ = nn::Linear(store, p + "point_token", 2, c.token_width, hidden, rng);
  for (int l = 0; l < c.transformer_layers; ++l) {
    transformer_.emplace_back(store, p + "transformer." + std::to_string(l), c.token_width,
                              c.transformer_heads, c.feed_forward, slope, rng);
  }
  lstm_ = nn::LstmStack(store, p + "lstm", c.tokens() * c.token_width + c.context_width,
                        c.lstm_hidden, c.lstm_layers, rng);
  point_head_ = nn::Linear(store, p + "point_head", c.lstm_hidden, 2 * c.points(), head, rng);
  joint_head_ = nn::Linear(store, p + "joint_head", c.lstm_hidden, c.joints, head, rng);
  // Table I: ConvTranspose 6 -> 18 -> 36 -> 3.
  const std::array<Index, 3> decoder_channels = {c.image_channels[0], c.image_channels[1], 3};
  decoder_ = conv_stack(store, p + "decoder", c.image_channels[2], decoder_channels, c.kernel, true,
                        slope, rng);
}

Var Satrrnn::extract_points(const Var& mask_b, const Var& mask_c) const {
  const Var b = ops::spatial_softmax(run(point_encoders_[0], mask_b), config_.temperature);
  const Var c = ops::spatial_softmax(run(point_encoders_[1], mask_c), config_.temperature);
  return ops::concat({b, c}, 1);
}

Var Satrrnn::extract_features(const Var& image) const {
  return run(image_encoder_, image);
}

Var Satrrnn::attend(const Var& points, const Var& joints, std::vector<Tensor>* attention) const {
  const Index n = joints.shape()[0];
  const Var joint = ops::reshape(joint_token_.forward(joints), {n, 1, config_.token_width});
  Var tokens = ops::concat({joint, point_token_.forward(points)}, 1);  // [N, 7, 20]
  if (attention) attention->assign(transformer_.size(), Tensor());
  for (size_t l = 0; l < transformer_.size(); ++l)
    tokens = transformer_[l].forward(tokens, attention ? &(*attention)[l] : nullptr);
  return ops::reshape(tokens, {n, config_.tokens() * config_.token_width});
}

Var Satrrnn::recur(const Var& attended, const Var& context,
                   std::vector<ops::LstmState>& state) const {
  return lstm_.step(ops::concat({attended, context}, 1), state);
}

Var Satrrnn::predict_points(const Var& h) const {
  return ops::reshape(point_head_.forward(h), {h.shape()[0], config_.points(), 2});
}

Var Satrrnn::predict_joints(const Var& h) const {
  return joint_head_.forward(h);
}

Var Satrrnn::decode(const Var& points, const Var& features) const {
  const Index size = config_.feature_size();
  return run(decoder_,
             ops::mul(ops::gaussian_heatmap(points, size, size, config_.heatmap_size), features));
}

}  // namespace slv
