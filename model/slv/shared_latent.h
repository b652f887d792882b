// The shared latent variables' connectors (the paper's Fig. 2-c): one small
// vector (dimension 5) per sequence, fed to both models.
//
//   motion side   (Linears 5-7):  slv -> 100 -> 100             -> into the LSTM input
//   language side (Linears 8-19): slv -> n_embd -> n_embd -> one projection per
//                                 RWKV block, added to the block's residual stream
//
// The paper lists 12 linears for its 12 blocks with "layer=3"; this wiring
// reads that as a shared two-layer MLP followed by one linear per block.
#pragma once

#include <string>
#include <vector>

#include "nn/layers.h"

namespace slv {

struct SharedLatentConfig {
  Index dim = 5;
  Index motion_width = 100;  // Linears 5-7: hid = 100
  int motion_layers = 2;     // Linears 5-7: layer = 2
  int language_layers = 2;   // shared MLP before the per-block projections, width n_embd
};

class SharedLatent {
 public:
  SharedLatent(ParameterStore& store, const SharedLatentConfig& config, Index rwkv_width,
               int rwkv_blocks, Rng& rng, const std::string& prefix = "slv.");
  const SharedLatentConfig& config() const { return config_; }

  Var motion_context(const Var& slv) const;                // [B, dim] -> [B, motion_width]
  std::vector<Var> language_inputs(const Var& slv) const;  // [B, dim] -> blocks x [B, rwkv_width]

 private:
  SharedLatentConfig config_;
  nn::Mlp motion_, language_;
  std::vector<nn::Linear> block_projections_;
};

}  // namespace slv
