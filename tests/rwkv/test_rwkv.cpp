// RWKV-4: sentence mode against token-by-token mode, against a plain
// double-precision implementation of the published recurrence, checkpoint
// namings, and gradients into the per-block inputs with frozen weights.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>

#include "rwkv/checkpoint.h"
#include "rwkv/rwkv.h"

namespace slv {
namespace {

constexpr RwkvConfig kSmall{2, 16, 40, 24};

// A model whose every weight is random (the training init zeroes some
// projections, which would hide mistakes behind them).
struct RandomRwkv {
  ParameterStore store;
  Rng rng{7};
  Rwkv rwkv;
  explicit RandomRwkv(RwkvConfig config = kSmall) : rwkv(store, config, rng) {
    Rng values(11);
    for (Parameter* p : store.all()) {
      if (p->value().rank() == 2) p->value() = normal(p->value().shape, 0.4f, values);
    }
  }
};

const std::vector<std::vector<int>> kTokens = {{3, 17, 0, 39, 5, 5, 21}, {8, 1, 30, 12, 2, 33, 9}};

float max_abs(const Eigen::ArrayXf& a) {
  return a.abs().maxCoeff();
}

TEST(Rwkv, TokenByTokenWithCarriedStateGivesTheSentenceLogits) {
  RandomRwkv m;
  const Tensor whole = m.rwkv.forward(kTokens).value();
  RwkvState state = m.rwkv.initial_state(2);
  const Index steps = kTokens[0].size(), vocab = kSmall.vocab;
  for (Index t = 0; t < steps; ++t) {
    const Tensor step = m.rwkv.forward({{kTokens[0][t]}, {kTokens[1][t]}}, {}, &state).value();
    for (Index b = 0; b < 2; ++b) {
      const Eigen::ArrayXf expected = whole.data.segment((b * steps + t) * vocab, vocab);
      const Eigen::ArrayXf got = step.data.segment(b * vocab, vocab);
      EXPECT_LE(max_abs(got - expected), 1e-5f * std::max(1.0f, max_abs(expected)))
          << "batch " << b << " t " << t;
    }
  }
}

// rwkv.md §1.3-1.6 for one sequence, in double, with the unscaled recurrence
// a_t = e^w a_{t-1} + e^k v, b_t = e^w b_{t-1} + e^k (fine for these sizes).
std::vector<std::vector<double>> reference_logits(ParameterStore& store, const RwkvConfig& cfg,
                                                  const std::vector<int>& tokens) {
  const int c = cfg.n_embd, f = cfg.ffn_width();
  auto vec = [&](const std::string& n) {
    const Tensor& t = store.at(n).value();
    return std::vector<double>(t.data.data(), t.data.data() + t.numel());
  };
  auto matvec = [&](const std::string& n, const std::vector<double>& x) {
    const Tensor& w = store.at(n).value();
    std::vector<double> y(w.shape[0], 0.0);
    for (Index i = 0; i < w.shape[0]; ++i)
      for (Index j = 0; j < w.shape[1]; ++j) y[i] += double(w.data[i * w.shape[1] + j]) * x[j];
    return y;
  };
  auto ln = [&](std::vector<double> x, const std::string& n) {
    double mean = 0, var = 0;
    for (double v : x) mean += v / x.size();
    for (double v : x) var += (v - mean) * (v - mean) / x.size();
    const auto g = vec(n + ".weight"), b = vec(n + ".bias");
    for (size_t i = 0; i < x.size(); ++i)
      x[i] = (x[i] - mean) / std::sqrt(var + 1e-5) * g[i] + b[i];
    return x;
  };
  auto sig = [](double z) { return 1.0 / (1.0 + std::exp(-z)); };
  struct L {
    std::vector<double> att_xx, ffn_xx, a, b;
  };
  std::vector<L> st(cfg.n_layer, L{std::vector<double>(c, 0), std::vector<double>(c, 0),
                                   std::vector<double>(c, 0), std::vector<double>(c, 0)});
  std::vector<std::vector<double>> out;
  for (int tok : tokens) {
    const Tensor& emb = store.at("emb.weight").value();
    std::vector<double> x(emb.data.data() + tok * c, emb.data.data() + (tok + 1) * c);
    x = ln(x, "blocks.0.ln0");
    for (int i = 0; i < cfg.n_layer; ++i) {
      const std::string p = "blocks." + std::to_string(i) + ".";
      std::vector<double> xa = ln(x, p + "ln1"), xk(c), xv(c), xr(c);
      const auto mk = vec(p + "att.time_mix_k"), mv = vec(p + "att.time_mix_v"),
                 mr = vec(p + "att.time_mix_r");
      for (int h = 0; h < c; ++h) {
        xk[h] = xa[h] * mk[h] + st[i].att_xx[h] * (1 - mk[h]);
        xv[h] = xa[h] * mv[h] + st[i].att_xx[h] * (1 - mv[h]);
        xr[h] = xa[h] * mr[h] + st[i].att_xx[h] * (1 - mr[h]);
      }
      st[i].att_xx = xa;
      auto r = matvec(p + "att.receptance.weight", xr), k = matvec(p + "att.key.weight", xk),
           v = matvec(p + "att.value.weight", xv);
      const auto decay = vec(p + "att.time_decay"), first = vec(p + "att.time_first");
      std::vector<double> rwkv(c);
      for (int h = 0; h < c; ++h) {
        const double w = -std::exp(decay[h]), e = std::exp(first[h] + k[h]);
        rwkv[h] = sig(r[h]) * (st[i].a[h] + e * v[h]) / (st[i].b[h] + e);
        st[i].a[h] = std::exp(w) * st[i].a[h] + std::exp(k[h]) * v[h];
        st[i].b[h] = std::exp(w) * st[i].b[h] + std::exp(k[h]);
      }
      auto att = matvec(p + "att.output.weight", rwkv);
      for (int h = 0; h < c; ++h) x[h] += att[h];
      std::vector<double> xf = ln(x, p + "ln2"), fk(c), fr(c);
      const auto fmk = vec(p + "ffn.time_mix_k"), fmr = vec(p + "ffn.time_mix_r");
      for (int h = 0; h < c; ++h) {
        fk[h] = xf[h] * fmk[h] + st[i].ffn_xx[h] * (1 - fmk[h]);
        fr[h] = xf[h] * fmr[h] + st[i].ffn_xx[h] * (1 - fmr[h]);
      }
      st[i].ffn_xx = xf;
      auto kk = matvec(p + "ffn.key.weight", fk);
      for (int j = 0; j < f; ++j) kk[j] = std::pow(std::max(kk[j], 0.0), 2);
      auto vv = matvec(p + "ffn.value.weight", kk), rr = matvec(p + "ffn.receptance.weight", fr);
      for (int h = 0; h < c; ++h) x[h] += sig(rr[h]) * vv[h];
    }
    out.push_back(matvec("head.weight", ln(x, "ln_out")));
  }
  return out;
}

TEST(Rwkv, SentenceLogitsMatchAPlainDoublePrecisionRecurrence) {
  RandomRwkv m;
  const Tensor logits = m.rwkv.forward({kTokens[0]}).value();
  const auto expected = reference_logits(m.store, kSmall, kTokens[0]);
  double worst = 0;
  for (size_t t = 0; t < expected.size(); ++t)
    for (int v = 0; v < kSmall.vocab; ++v)
      worst = std::max(worst, std::abs(logits.data[t * kSmall.vocab + v] - expected[t][v]));
  EXPECT_LT(worst, 1e-4);
}

Tensor logits_after_round_trip(ParameterStore& store, const Rwkv& rwkv,
                               RwkvCheckpoint::Naming naming, RwkvConfig* config_out) {
  const SafetensorsFile file = rwkv_checkpoint_file(store, rwkv, naming);
  const std::vector<uint8_t> bytes = serialize_safetensors(file.tensors, {}, DType::F32);
  const RwkvCheckpoint ckpt = read_rwkv_checkpoint(parse_safetensors(bytes.data(), bytes.size()));
  EXPECT_EQ(ckpt.naming, naming);
  ParameterStore loaded_store;
  Rng rng(99);
  Rwkv loaded(loaded_store, ckpt.config, rng);
  loaded_store.assign(ckpt.weights);
  *config_out = ckpt.config;
  return loaded.forward(kTokens).value();
}

TEST(RwkvCheckpoint, BlinkDlAndHuggingFaceNamingsLoadToIdenticalLogits) {
  RandomRwkv m;
  const Tensor original = m.rwkv.forward(kTokens).value();
  RwkvConfig blink_cfg, hf_cfg;
  const Tensor blink =
      logits_after_round_trip(m.store, m.rwkv, RwkvCheckpoint::Naming::BlinkDL, &blink_cfg);
  const Tensor hf =
      logits_after_round_trip(m.store, m.rwkv, RwkvCheckpoint::Naming::HuggingFace, &hf_cfg);
  for (const RwkvConfig& c : {blink_cfg, hf_cfg}) {
    EXPECT_EQ(c.n_layer, kSmall.n_layer);
    EXPECT_EQ(c.n_embd, kSmall.n_embd);
    EXPECT_EQ(c.vocab, kSmall.vocab);
    EXPECT_EQ(c.ffn_width(), kSmall.ffn_width());
  }
  EXPECT_TRUE((blink.data == original.data).all());
  EXPECT_TRUE((hf.data == original.data).all());
}

TEST(RwkvCheckpoint, FilesUseEachNamingsSpellingAndVectorShape) {
  RandomRwkv m;
  const auto hf = rwkv_checkpoint_file(m.store, m.rwkv, RwkvCheckpoint::Naming::HuggingFace);
  ASSERT_TRUE(hf.tensors.count("rwkv.blocks.1.attention.time_mix_key"));
  EXPECT_EQ(hf.tensors.at("rwkv.blocks.1.attention.time_mix_key").shape, (Shape{1, 1, 16}));
  EXPECT_TRUE(hf.tensors.count("rwkv.blocks.0.pre_ln.weight"));
  EXPECT_TRUE(hf.tensors.count("rwkv.embeddings.weight"));
  EXPECT_TRUE(hf.tensors.count("rwkv.blocks.0.feed_forward.time_mix_receptance"));
  EXPECT_TRUE(hf.tensors.count("head.weight"));
  EXPECT_EQ(blinkdl_name("rwkv.blocks.3.feed_forward.key.weight"), "blocks.3.ffn.key.weight");
  const auto blink = rwkv_checkpoint_file(m.store, m.rwkv, RwkvCheckpoint::Naming::BlinkDL);
  EXPECT_EQ(blink.tensors.at("blocks.1.ffn.time_mix_r").shape, (Shape{1, 1, 16}));
  EXPECT_EQ(blink.tensors.size(), hf.tensors.size());
}

TEST(RwkvCheckpoint, BadCheckpointsAreRejectedNamingTheTensor) {
  RandomRwkv m;
  SafetensorsFile file = rwkv_checkpoint_file(m.store, m.rwkv, RwkvCheckpoint::Naming::BlinkDL);
  SafetensorsFile no_emb = file;
  no_emb.tensors.erase("emb.weight");
  EXPECT_THAT(
      [&] { read_rwkv_checkpoint(no_emb); },
      testing::ThrowsMessage<std::invalid_argument>(testing::HasSubstr("no tensor 'emb.weight'")));

  auto assign_error = [&](const SafetensorsFile& f) {
    const RwkvCheckpoint ckpt = read_rwkv_checkpoint(f);
    ParameterStore store;
    Rng rng(1);
    Rwkv target(store, kSmall, rng);
    try {
      store.assign(ckpt.weights);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  SafetensorsFile missing = file;
  missing.tensors.erase("blocks.1.att.key.weight");
  EXPECT_THAT(assign_error(missing),
              testing::HasSubstr("missing tensor 'blocks.1.att.key.weight'"));
  SafetensorsFile extra = file;
  extra.tensors.emplace("blocks.0.att.head_q.weight", Tensor({2, 2}));
  EXPECT_THAT(assign_error(extra),
              testing::HasSubstr("unexpected tensor 'blocks.0.att.head_q.weight'"));
  SafetensorsFile wrong = file;
  wrong.tensors.at("blocks.0.ffn.value.weight") = Tensor({16, 23});
  EXPECT_THAT(assign_error(wrong),
              testing::HasSubstr("'blocks.0.ffn.value.weight' has shape [16, 23]"));
}

TEST(Rwkv, PerBlockInputsGetFiniteDifferenceGradientsThroughFrozenWeights) {
  RandomRwkv m;
  m.store.set_frozen("", true);
  Rng rng(5);
  std::vector<Var> extra;
  for (int i = 0; i < kSmall.n_layer; ++i) extra.emplace_back(normal({2, 16}, 0.5f, rng), true);
  const Tensor seed = normal({2, 7, kSmall.vocab}, 1.0f, rng);
  auto objective = [&] {  // sum(seed * logits), in double
    return (m.rwkv.forward(kTokens, extra).value().data.cast<double>() * seed.data.cast<double>())
        .sum();
  };
  Tape tape;
  Var logits;
  {
    Recording on(tape);
    logits = m.rwkv.forward(kTokens, extra);
  }
  tape.backward(logits, seed);
  for (Parameter* p : m.store.all()) EXPECT_FALSE(p->var().has_grad()) << p->name();
  for (int i = 0; i < kSmall.n_layer; ++i) {
    ASSERT_TRUE(extra[i].has_grad());
    for (Index j : {0, 5, 16 + 9}) {
      const float h = 1e-2f, x0 = extra[i].value().data[j];
      extra[i].mutable_value().data[j] = x0 + h;
      const double up = objective();
      extra[i].mutable_value().data[j] = x0 - h;
      const double down = objective();
      extra[i].mutable_value().data[j] = x0;
      const double numeric = (up - down) / (2 * h), analytic = extra[i].grad().data[j];
      EXPECT_NEAR(analytic, numeric, 2e-2 * std::max(1.0, std::abs(numeric)))
          << "block " << i << " element " << j;
    }
  }
}

}  // namespace
}  // namespace slv
