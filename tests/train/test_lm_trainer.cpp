// Language-model pretraining: framing, perplexity, and that training lowers it.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include "rwkv/sentences.h"
#include "train/lm_trainer.h"

namespace slv {
namespace {

TEST(Sentences, FramingAddsBosAndEosAndPadsTargetsWithIgnore) {
  const FramedSentences f = frame_sentences({{5, 6, 7}, {8}});
  ASSERT_EQ(f.inputs.size(), 2u);
  EXPECT_EQ(f.inputs[0], (std::vector<int>{kEndOfText, 5, 6, 7}));
  EXPECT_EQ(f.inputs[1], (std::vector<int>{kEndOfText, 8, kEndOfText, kEndOfText}));
  EXPECT_EQ(f.targets, (std::vector<int>{5, 6, 7, kEndOfText, 8, kEndOfText, -1, -1}));
}

TEST(LmTrainer, PerplexityIsTheExponentOfTheMeanTokenCrossEntropy) {
  ParameterStore store;
  Rng rng(3);
  Rwkv rwkv(store, RwkvConfig{1, 8, 20, 0}, rng);
  const std::vector<std::vector<int>> sentences = {{1, 2, 3}, {4, 5}, {6}};
  // By hand: each sentence alone, every position predicting the next id.
  double nll = 0;
  int tokens = 0;
  for (const auto& s : sentences) {
    std::vector<int> in = {kEndOfText}, target = s;
    in.insert(in.end(), s.begin(), s.end());
    target.push_back(kEndOfText);
    const Tensor logits = rwkv.forward({in}).value();
    for (size_t t = 0; t < target.size(); ++t) {
      const Eigen::ArrayXd row = logits.data.segment(t * 20, 20).cast<double>();
      nll += std::log(row.exp().sum()) - row[target[t]];
      ++tokens;
    }
  }
  EXPECT_NEAR(perplexity(rwkv, sentences, 2), std::exp(nll / tokens), 1e-4);
}

TEST(LmTrainer, TrainingOnARepetitiveCorpusCutsPerplexity) {
  ParameterStore store;
  Rng rng(4);
  Rwkv rwkv(store, RwkvConfig{2, 16, 24, 0}, rng);
  std::vector<std::vector<int>> corpus;
  for (int colour : {10, 11, 12}) {
    for (int verb : {3, 4, 5}) corpus.push_back({verb, 7, colour, 8});  // "lift the red cube"
  }
  const double before = perplexity(rwkv, corpus);
  LmOptions options;
  options.batch_size = 3;
  options.learning_rate = 1e-2;
  LmTrainer trainer(store, rwkv, corpus, options);
  double loss = 0;
  for (int e = 0; e < 60; ++e) loss = trainer.run_epoch();
  const double after = perplexity(rwkv, corpus);
  EXPECT_EQ(trainer.epochs_done(), 60);
  // Per 5 predictions the corpus leaves 3 (verb) x 3 (colour) choices: the best
  // possible perplexity is (3 * 3)^(1/5) ~ 1.55.
  EXPECT_LT(after, 2.0);
  EXPECT_LT(after, before / 5);
  EXPECT_NEAR(std::log(after), loss, 0.3);
}

TEST(LmTrainer, BatchesOfSimilarLengthCountEverySentenceOnceAnEpoch) {
  // Sentences of 1 to 6 tokens; at a vanishing learning rate the weights do not move, so an
  // epoch's mean loss is the corpus's whatever the batches, if each sentence is in one of them.
  std::vector<std::vector<int>> corpus;
  for (int n = 1; n <= 6; ++n) {
    for (int k = 0; k < 3; ++k) corpus.push_back(std::vector<int>(n, 3 + (n + k) % 9));
  }
  for (const std::optional<double> jitter : {std::optional<double>{}, {0.0}, {1.5}}) {
    ParameterStore store;
    Rng rng(5);
    Rwkv rwkv(store, RwkvConfig{1, 8, 16, 0}, rng);
    LmOptions options;
    options.batch_size = 4;
    options.learning_rate = 1e-30;
    options.length_jitter = jitter;
    LmTrainer trainer(store, rwkv, corpus, options);
    const double expected = std::log(perplexity(rwkv, corpus));
    for (int e = 0; e < 2; ++e) EXPECT_NEAR(trainer.run_epoch(), expected, 1e-5);
  }
}

TEST(LmTrainer, ResumingFromACheckpointContinuesBitForBit) {
  const std::string path = testing::TempDir() + "/lm_checkpoint.safetensors";
  const std::vector<std::vector<int>> corpus = {{3, 7, 10}, {4, 7, 11, 8}, {5, 12}, {3, 9}};
  LmOptions options;
  options.batch_size = 3;
  options.seed = 7;
  ParameterStore store_a;
  Rng rng_a(1);
  Rwkv a(store_a, RwkvConfig{1, 8, 16, 0}, rng_a);
  LmTrainer straight(store_a, a, corpus, options);
  straight.run_epoch();
  straight.save_checkpoint(path);
  straight.run_epoch();
  const double expected = straight.run_epoch();

  ParameterStore store_b;
  Rng rng_b(99);  // another initialisation: the checkpoint must overwrite it
  Rwkv b(store_b, RwkvConfig{1, 8, 16, 0}, rng_b);
  LmTrainer resumed(store_b, b, corpus, options);
  resumed.load_checkpoint(path);
  EXPECT_EQ(resumed.epochs_done(), 1);
  resumed.run_epoch();
  EXPECT_EQ(resumed.run_epoch(), expected);
  for (Parameter* p : store_a.all()) {
    EXPECT_TRUE((p->value().data == store_b.at(p->name()).value().data).all()) << p->name();
  }
  std::remove(path.c_str());
}

}  // namespace
}  // namespace slv
