#include "rwkv/rwkv.h"

#include <cmath>
#include <stdexcept>

namespace slv {
namespace {

using ops::add;
using ops::mul;
using ops::sub;

Tensor constant_vector(Index n, float value) {
  return Tensor::full({n}, value);
}

// xk = x * mu + shifted * (1 - mu), written as shifted + (x - shifted) * mu.
Var mix(const Var& x, const Var& shifted, const Var& mu) {
  return add(shifted, mul(sub(x, shifted), mu));
}

// The previous token's row for every position: [prev; x[0 .. T-2]] along T.
// `prev` [B, C] is the carried state, zeros for a fresh sequence.
Var token_shift(const Var& x, const Tensor& prev) {
  const Index batch = x.shape()[0], steps = x.shape()[1], width = x.shape()[2];
  Var first(Tensor({batch, 1, width}, prev.data));
  if (steps == 1) return first;
  return ops::concat({first, ops::slice(x, 1, 0, steps - 1)}, 1);
}

// The last time step of x [B, T, C] as a [B, C] tensor (the next token shift).
Tensor last_step(const Var& x) {
  const Index batch = x.shape()[0], steps = x.shape()[1], width = x.shape()[2];
  Tensor out({batch, width});
  for (Index b = 0; b < batch; ++b) {
    out.data.segment(b * width, width) =
        x.value().data.segment((b * steps + steps - 1) * width, width);
  }
  return out;
}

}  // namespace

Rwkv::Rwkv(ParameterStore& store, const RwkvConfig& config, Rng& rng, const std::string& prefix)
    : config_(config), prefix_(prefix) {
  if (config.n_layer < 1 || config.n_embd < 1 || config.vocab < 1 || config.ffn < 0) {
    throw std::invalid_argument("RWKV config needs n_layer, n_embd and vocab >= 1");
  }
  const Index c = config.n_embd, f = config.ffn_width(), v = config.vocab, layers = config.n_layer;
  auto param = [&](const std::string& name, Tensor value) {
    return store.add(prefix + name, std::move(value)).var();
  };
  // Matrices: scaled normal for the input projections, zero for the two
  // projections back into the residual stream and the channel-mix gate, so a
  // fresh model starts close to the identity (RWKV-4 "v4neo" initialisation,
  // with a scaled normal where BlinkDL uses an orthogonal matrix).
  auto matrix = [&](Index rows, Index cols) {
    return normal({rows, cols}, 1.0f / std::sqrt(float(cols)), rng);
  };
  emb_ = param("emb.weight", uniform({v, c}, -1e-4f, 1e-4f, rng));
  ln0_w_ = param("blocks.0.ln0.weight", constant_vector(c, 1.0f));
  ln0_b_ = param("blocks.0.ln0.bias", constant_vector(c, 0.0f));
  for (int i = 0; i < config.n_layer; ++i) {
    const std::string p = "blocks." + std::to_string(i) + ".";
    // Per-channel decay, bonus and mixing ratios that vary over channels and depth.
    const float depth = layers > 1 ? float(i) / float(layers - 1) : 0.0f;  // 0 -> 1
    const float shallowness = 1.0f - float(i) / float(layers);             // 1 -> ~0
    Tensor decay({c}), first({c}), mix_k({c}), mix_v({c}), mix_r({c});
    for (Index h = 0; h < c; ++h) {
      const float x = float(h) / float(c);
      decay.data[h] =
          -5.0f + 8.0f * std::pow(c > 1 ? float(h) / float(c - 1) : 0.0f, 0.7f + 1.3f * depth);
      first.data[h] = std::log(0.3f) + 0.5f * float((h + 1) % 3 - 1);
      mix_k.data[h] = std::pow(x, shallowness);
      mix_v.data[h] = std::pow(x, shallowness) + 0.3f * depth;
      mix_r.data[h] = std::pow(x, 0.5f * shallowness);
    }
    Block b;
    b.ln1_w = param(p + "ln1.weight", constant_vector(c, 1.0f));
    b.ln1_b = param(p + "ln1.bias", constant_vector(c, 0.0f));
    b.ln2_w = param(p + "ln2.weight", constant_vector(c, 1.0f));
    b.ln2_b = param(p + "ln2.bias", constant_vector(c, 0.0f));
    b.att_decay = param(p + "att.time_decay", decay);
    b.att_first = param(p + "att.time_first", first);
    b.att_mix_k = param(p + "att.time_mix_k", mix_k);
    b.att_mix_v = param(p + "att.time_mix_v", mix_v);
    b.att_mix_r = param(p + "att.time_mix_r", mix_r);
    b.att_key = param(p + "att.key.weight", matrix(c, c));
    b.att_value = param(p + "att.value.weight", matrix(c, c));
    b.att_receptance = param(p + "att.receptance.weight", matrix(c, c));
    b.att_output = param(p + "att.output.weight", Tensor({c, c}));
    b.ffn_mix_k = param(p + "ffn.time_mix_k", mix_k);
    b.ffn_mix_r = param(p + "ffn.time_mix_r", mix_k);
    b.ffn_key = param(p + "ffn.key.weight", matrix(f, c));
    b.ffn_receptance = param(p + "ffn.receptance.weight", Tensor({c, c}));
    b.ffn_value = param(p + "ffn.value.weight", Tensor({c, f}));
    blocks_.push_back(b);
  }
  ln_out_w_ = param("ln_out.weight", constant_vector(c, 1.0f));
  ln_out_b_ = param("ln_out.bias", constant_vector(c, 0.0f));
  head_ = param("head.weight", matrix(v, c));
}

RwkvState Rwkv::initial_state(Index batch) const {
  const Index c = config_.n_embd;
  RwkvState state;
  for (int i = 0; i < config_.n_layer; ++i) {
    Tensor wkv({batch, 3, c});
    for (Index b = 0; b < batch; ++b)
      wkv.data.segment((b * 3 + 2) * c, c).setConstant(ops::kWkvEmptyLogScale);
    state.layers.push_back({Tensor({batch, c}), Tensor({batch, c}), std::move(wkv)});
  }
  return state;
}

Var Rwkv::time_mix(const Block& b, const Var& x, RwkvState::Layer* state) const {
  const Var shifted = token_shift(x, state->att_shift);
  const Var r = ops::sigmoid(ops::linear(mix(x, shifted, b.att_mix_r), b.att_receptance, Var()));
  const Var k = ops::linear(mix(x, shifted, b.att_mix_k), b.att_key, Var());
  const Var v = ops::linear(mix(x, shifted, b.att_mix_v), b.att_value, Var());
  const Var w = ops::scale(ops::exp(b.att_decay), -1.0f);  // per-step log decay -exp(time_decay)
  ops::WkvResult wkv = ops::wkv(w, b.att_first, k, v, Var(state->wkv));
  state->att_shift = last_step(x);
  state->wkv = std::move(wkv.state);
  return ops::linear(mul(r, wkv.y), b.att_output, Var());
}

Var Rwkv::channel_mix(const Block& b, const Var& x, RwkvState::Layer* state) const {
  const Var shifted = token_shift(x, state->ffn_shift);
  const Var r = ops::sigmoid(ops::linear(mix(x, shifted, b.ffn_mix_r), b.ffn_receptance, Var()));
  const Var k = ops::squared_relu(ops::linear(mix(x, shifted, b.ffn_mix_k), b.ffn_key, Var()));
  state->ffn_shift = last_step(x);
  return mul(r, ops::linear(k, b.ffn_value, Var()));
}

Var Rwkv::forward(const std::vector<std::vector<int>>& tokens, const std::vector<Var>& extra,
                  RwkvState* state) const {
  if (tokens.empty() || tokens[0].empty())
    throw std::invalid_argument("RWKV forward needs at least one token");
  const Index batch = static_cast<Index>(tokens.size()),
              steps = static_cast<Index>(tokens[0].size());
  const Index c = config_.n_embd;
  std::vector<int> ids;
  for (const auto& row : tokens) {
    if (static_cast<Index>(row.size()) != steps)
      throw std::invalid_argument("RWKV batch rows differ in length");
    ids.insert(ids.end(), row.begin(), row.end());
  }
  if (!extra.empty() && extra.size() != blocks_.size()) {
    throw std::invalid_argument("RWKV forward needs one extra input per block or none");
  }
  RwkvState fresh;
  if (!state) fresh = initial_state(batch);
  RwkvState& s = state ? *state : fresh;
  if (s.layers.size() != blocks_.size() || s.layers[0].att_shift.shape != Shape{batch, c}) {
    throw std::invalid_argument("RWKV state does not match the model and batch");
  }

  Var x = ops::reshape(ops::embedding(emb_, ids), {batch, steps, c});
  x = ops::layer_norm(x, ln0_w_, ln0_b_);
  for (size_t i = 0; i < blocks_.size(); ++i) {
    const Block& b = blocks_[i];
    if (!extra.empty()) x = add(x, ops::reshape(extra[i], {batch, 1, c}));
    x = add(x, time_mix(b, ops::layer_norm(x, b.ln1_w, b.ln1_b), &s.layers[i]));
    x = add(x, channel_mix(b, ops::layer_norm(x, b.ln2_w, b.ln2_b), &s.layers[i]));
  }
  return ops::linear(ops::layer_norm(x, ln_out_w_, ln_out_b_), head_, Var());
}

}  // namespace slv
