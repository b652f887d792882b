#include "slv/shared_latent.h"

namespace slv {
namespace {

// Both connectors start from the SLV, which is zero at the start of training
// and of every error regression. A layer norm right after the first linear
// would normalise a constant vector (its bias) there, multiplying gradients by
// 1/sqrt(eps); so the first layer is linear + leaky ReLU and only the later
// layers are layer-normalised.
nn::Mlp connector(ParameterStore& store, const std::string& name, Index in, Index width, int layers,
                  Rng& rng) {
  nn::Mlp mlp;
  for (int i = 0; i < layers; ++i) {
    const nn::Activation act{i > 0, true, 0.3f};
    mlp.layers.emplace_back(store, name + "." + std::to_string(i), i == 0 ? in : width, width, act,
                            rng);
  }
  return mlp;
}

}  // namespace

SharedLatent::SharedLatent(ParameterStore& store, const SharedLatentConfig& config,
                           Index rwkv_width, int rwkv_blocks, Rng& rng, const std::string& prefix)
    : config_(config) {
  motion_ = connector(store, prefix + "motion", config.dim, config.motion_width,
                      config.motion_layers, rng);
  language_ =
      connector(store, prefix + "language", config.dim, rwkv_width, config.language_layers, rng);
  for (int b = 0; b < rwkv_blocks; ++b) {
    nn::Linear projection(store, prefix + "language_block." + std::to_string(b), rwkv_width,
                          rwkv_width, nn::Activation{}, rng);
    // Zero at first, so joint training starts from the pretrained language model unchanged.
    projection.weight.mutable_value().data.setZero();
    block_projections_.push_back(projection);
  }
}

Var SharedLatent::motion_context(const Var& slv) const {
  return motion_.forward(slv);
}

std::vector<Var> SharedLatent::language_inputs(const Var& slv) const {
  const Var shared = language_.forward(slv);
  std::vector<Var> inputs;
  for (const nn::Linear& p : block_projections_) inputs.push_back(p.forward(shared));
  return inputs;
}

}  // namespace slv
