// RWKV-4 (the "Pile" architecture of BlinkDL's RWKV-LM), as a differentiable
// model on the autodiff ops. See ../shared/reference/rwkv.md for the math.
//
//   x = LN0(emb[token])
//   per block i:  x += extra[i]                    (optional: the SLV wiring)
//                 x += TimeMix(LN1(x))             (token shift, WKV, receptance)
//                 x += ChannelMix(LN2(x))          (token shift, squared ReLU)
//   logits = head(LN_out(x))
//
// One forward serves both modes: a whole sentence at once ("GPT mode", used by
// training and the error regression) and one token at a time ("RNN mode",
// used for decoding), which is the same call with T = 1 and a carried state.
// Parameter names follow BlinkDL's checkpoints (emb.weight,
// blocks.0.att.time_decay, ...), with time_mix vectors stored as [C].
#pragma once

#include <string>
#include <vector>

#include "autodiff/ops.h"
#include "nn/parameters.h"

namespace slv {

// The defaults are the size of the shipped model's language model, which the
// project pretrains on its own instruction corpus; RWKV-4-Pile-169M is
// {12, 768, 50277}.
struct RwkvConfig {
  int n_layer = 4;
  int n_embd = 128;
  int vocab = 1024;
  int ffn = 0;  // channel-mix width; 0 means 4 * n_embd as in RWKV-4
  int ffn_width() const { return ffn > 0 ? ffn : 4 * n_embd; }
};

// The recurrent state of a batch of sequences, per layer: the previous token's
// LN1 and LN2 outputs (token shift) and the WKV state (aa, bb, pp).
struct RwkvState {
  struct Layer {
    Tensor att_shift;  // [B, C]
    Tensor ffn_shift;  // [B, C]
    Tensor wkv;        // [B, 3, C]
  };
  std::vector<Layer> layers;
};

class Rwkv {
 public:
  // Registers the weights in `store` under `prefix` + BlinkDL names,
  // initialised as RWKV-4 is for training from scratch (see rwkv.cpp).
  Rwkv(ParameterStore& store, const RwkvConfig& config, Rng& rng, const std::string& prefix = "");

  const RwkvConfig& config() const { return config_; }
  const std::string& prefix() const { return prefix_; }

  // The state before any token: zeros, and pp = -1e30.
  RwkvState initial_state(Index batch) const;

  // tokens: B sequences of the same length T. extra: empty, or one [B, C] Var
  // per block added to the residual stream at the block's start. state: when
  // given, the sequences continue from it and it is updated to the state
  // after the last token. Returns logits [B, T, vocab].
  Var forward(const std::vector<std::vector<int>>& tokens, const std::vector<Var>& extra = {},
              RwkvState* state = nullptr) const;

 private:
  struct Block {
    Var ln1_w, ln1_b, ln2_w, ln2_b;
    Var att_decay, att_first, att_mix_k, att_mix_v, att_mix_r;
    Var att_key, att_value, att_receptance, att_output;
    Var ffn_mix_k, ffn_mix_r, ffn_key, ffn_receptance, ffn_value;
  };
  Var time_mix(const Block& b, const Var& x, RwkvState::Layer* state) const;
  Var channel_mix(const Block& b, const Var& x, RwkvState::Layer* state) const;

  RwkvConfig config_;
  std::string prefix_;
  Var emb_, ln0_w_, ln0_b_, ln_out_w_, ln_out_b_, head_;
  std::vector<Block> blocks_;
};

}  // namespace slv
