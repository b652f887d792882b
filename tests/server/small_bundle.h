// A small model for the server's tests: 16x16 images, 4 joints, a 2-layer RWKV, random weights.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "bundle/bundle.h"

namespace slv::server {

// A small model (16x16 images, 4 joints, a 2-layer RWKV) with random weights.
inline LoadedBundle small_bundle(uint64_t seed = 1) {
  BundleInfo info;
  SatrrnnConfig& s = info.config.satrrnn;
  s.image_size = 16;
  s.joints = 4;
  s.image_channels = {4, 4, 3};
  s.point_channels = {3, 3, 3};
  s.token_width = 8;
  s.transformer_layers = 1;
  s.transformer_heads = 2;
  s.feed_forward = 16;
  s.lstm_hidden = 12;
  s.lstm_layers = 2;
  s.context_width = 12;  // the SLV connector's width
  info.config.rwkv = RwkvConfig{2, 16, 300, 32};
  info.config.slv = SharedLatentConfig{5, 12, 1, 1};
  info.normalisation = Normalisation{{-3, -2, -3, 0}, {3, 2, 3, 0.04f}, 0.1f, 0.9f};
  info.er.iterations = 4;
  std::vector<std::string> corpus;
  for (const char* verb : {"Lift", "Roll", "Stack"})
    for (const char* colour : {"red", "green", "blue"})
      corpus.push_back(std::string(verb) + " the " + colour + " cube");
  Rng rng(seed);
  auto model = std::make_unique<JointModel>(info.config, rng);
  return LoadedBundle{info, std::move(model), Tokenizer::train(corpus, 300, {"<|endoftext|>"}),
                      std::string(64, '0')};
}

}  // namespace slv::server
