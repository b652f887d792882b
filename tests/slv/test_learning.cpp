// The learning proof, without a simulator: two coloured squares drift over a
// plain background and the "joints" follow the one the instruction names.
// After pretraining the language model and a short joint training, every loss
// term must have fallen, and the error regression on instructions never seen
// in training must land next to the training SLVs of the right behaviour.
//
// Knobs for continuing this work: LEARNING_SEED=n changes the seed,
// LEARNING_VERBOSE=1 prints the SLVs and every ER loss curve. Measured on the
// development machine at seeds 2024 and 1 to 7: 10 of 10 at seven, 9 of 10 at
// seed 4 (docs/model.md has the losses and the ER settings tried).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <sstream>

#include "slv/error_regression.h"
#include "train/lm_trainer.h"
#include "train/trainer.h"

namespace slv {
namespace {

constexpr Index kSize = 32;  // a small image keeps the test inside CI's budget
constexpr Index kFrames = 8;

// A word-level vocabulary is enough here; id 0 is BOS/EOS.
const std::vector<std::string> kWords = {"<eot>", "follow", "track",  "the",
                                         "red",   "blue",   "square", "please"};

std::vector<int> tokens(const std::string& sentence) {
  std::vector<int> ids;
  std::istringstream words(sentence);
  for (std::string w; words >> w;) {
    const auto it = std::find(kWords.begin(), kWords.end(), w);
    if (it == kWords.end()) throw std::runtime_error("unknown word " + w);
    ids.push_back(static_cast<int>(it - kWords.begin()));
  }
  return ids;
}

// The held-out forms recombine word pairs of the training forms. The
// language model is pretrained on all of them (step 1): a 2 x 32 RWKV trained
// on six sentences cannot generalise grammar, and a form it has never seen
// costs so much at its surprising words that their gradient drowns the
// colour's (measured: 7 to 9 of 10 at some seeds when pretrained on the
// training forms alone).
const std::vector<std::string> kTrainTemplates = {
    "follow the {} square", "track the {} square", "please follow the {} square",
    "please track {}",      "follow {}",           "please follow {}"};
const std::vector<std::string> kHeldOutTemplates = {"please track the {} square", "track {}"};

std::string fill(const std::string& tmpl, const std::string& colour) {
  std::string s = tmpl;
  s.replace(s.find("{}"), 2, colour);
  return s;
}

// The language loss no SLV can remove: which template a step draws is random,
// so even a model that knows the colour pays the entropy of the next word
// among the templates sharing its prefix (mean over tokens, as the trainer
// averages, for the framed targets s + <eot>).
double template_entropy_per_token() {
  std::vector<std::vector<int>> sentences;
  for (const std::string& tmpl : kTrainTemplates) {
    sentences.push_back(tokens(fill(tmpl, "red")));
    sentences.back().push_back(0);
  }
  double nats = 0;
  Index count = 0;
  for (const std::vector<int>& s : sentences) {
    for (size_t k = 0; k < s.size(); ++k, ++count) {
      int with_prefix = 0, with_next = 0;
      for (const std::vector<int>& other : sentences) {
        if (other.size() <= k || !std::equal(s.begin(), s.begin() + k, other.begin())) continue;
        ++with_prefix;
        with_next += other[k] == s[k];
      }
      nats -= std::log(static_cast<double>(with_next) / with_prefix);
    }
  }
  return nats / count;
}

struct Layout {
  float x[2], y[2], dx[2], dy[2];  // square 0 is red, square 1 blue; centres in [0, 1]
};

Layout random_layout(Rng& rng) {
  std::uniform_real_distribution<float> pos(0.2f, 0.8f), vel(-0.04f, 0.04f);
  Layout l;
  for (int s = 0; s < 2; ++s)
    l.x[s] = pos(rng), l.y[s] = pos(rng), l.dx[s] = vel(rng), l.dy[s] = vel(rng);
  return l;
}

// Frame t: grey background, red and blue 6-pixel squares; the masks hold one
// square each (what the mask predictor gives for a scene with two cubes).
void render(const Layout& l, Index t, float* image, float* mask_red, float* mask_blue) {
  const Index plane = kSize * kSize;
  for (Index i = 0; i < 3 * plane; ++i) image[i] = mask_red[i] = mask_blue[i] = 0.3f;
  for (int s = 0; s < 2; ++s) {
    const Index cx = static_cast<Index>((l.x[s] + l.dx[s] * t) * (kSize - 1));
    const Index cy = static_cast<Index>((l.y[s] + l.dy[s] * t) * (kSize - 1));
    float* mask = s == 0 ? mask_red : mask_blue;
    for (Index y = std::max<Index>(0, cy - 3); y < std::min(kSize, cy + 3); ++y) {
      for (Index x = std::max<Index>(0, cx - 3); x < std::min(kSize, cx + 3); ++x) {
        for (Index ch = 0; ch < 3; ++ch) {
          const float v = (s == 0 ? ch == 0 : ch == 2) ? 0.9f : 0.1f;
          image[ch * plane + y * kSize + x] = mask[ch * plane + y * kSize + x] = v;
        }
      }
    }
  }
}

// Joints: the followed square's centre in [0.1, 0.9], the other six fixed.
void joints_following(const Layout& l, int target, Index t, float* joints) {
  for (Index j = 0; j < 8; ++j) joints[j] = 0.5f;
  joints[0] = 0.1f + 0.8f * (l.x[target] + l.dx[target] * t);
  joints[1] = 0.1f + 0.8f * (l.y[target] + l.dy[target] * t);
}

TrainingSequence make_sequence(const Layout& l, int target) {
  const Index frame = 3 * kSize * kSize;
  TrainingSequence s{Tensor({kFrames, 3, kSize, kSize}),
                     Tensor({kFrames, 3, kSize, kSize}),
                     Tensor({kFrames, 3, kSize, kSize}),
                     Tensor({kFrames, 8}),
                     {}};
  for (Index t = 0; t < kFrames; ++t) {
    render(l, t, s.images.ptr() + t * frame, s.masks_b.ptr() + t * frame,
           s.masks_c.ptr() + t * frame);
    joints_following(l, target, t, s.joints.ptr() + t * 8);
  }
  for (const std::string& tmpl : kTrainTemplates)
    s.instructions.push_back(tokens(fill(tmpl, target ? "blue" : "red")));
  return s;
}

JointConfig learning_config() {
  JointConfig c;
  c.satrrnn.image_size = kSize;
  c.rwkv = RwkvConfig{2, 32, static_cast<int>(kWords.size()), 0};
  return c;
}

TEST(LearningProof, LossesFallAndTheErrorRegressionRecognisesUnseenInstructions) {
  Rng rng(std::getenv("LEARNING_SEED") ? std::stoul(std::getenv("LEARNING_SEED")) : 2024);
  JointModel model(learning_config(), rng);

  // 1. Pretrain the language model on every sentence form, as a real language
  // model knows the language; the joint training below never sees the held-out
  // forms, so the SLV must carry the colour to them through the language model.
  std::vector<std::vector<int>> corpus;
  for (const char* colour : {"red", "blue"}) {
    for (const std::string& tmpl : kTrainTemplates) corpus.push_back(tokens(fill(tmpl, colour)));
    for (const std::string& tmpl : kHeldOutTemplates) corpus.push_back(tokens(fill(tmpl, colour)));
  }
  LmOptions lm;
  lm.batch_size = 16;
  lm.learning_rate = 1e-2;
  LmTrainer lm_trainer(model.parameters(), model.rwkv(), corpus, lm);
  for (int e = 0; e < 80; ++e) lm_trainer.run_epoch();

  // 2. Joint training: 8 sequences, half following red, half blue.
  std::vector<TrainingSequence> data;
  std::vector<int> behaviour;
  for (int i = 0; i < 8; ++i) {
    data.push_back(make_sequence(random_layout(rng), i % 2));
    behaviour.push_back(i % 2);
  }
  TrainOptions options;
  options.batch_size = 8;
  options.learning_rate = 3e-3;
  options.seed = 7;
  options.slv_learning_rate_scale = 10.0;
  Trainer trainer(model, data, options);
  const EpochStats first = trainer.run_epoch();
  EpochStats last;
  for (int e = 1; e < 300; ++e) last = trainer.run_epoch();
  std::printf(
      "losses first -> last: joint %.4f -> %.4f, image %.4f -> %.4f, point %.4f -> %.4f, language "
      "%.4f -> %.4f\n",
      first.joint, last.joint, first.image, last.image, first.point, last.point, first.language,
      last.language);
  EXPECT_LT(last.joint, first.joint / 100);
  EXPECT_LT(last.image, first.image / 10);
  EXPECT_LT(last.point, first.point / 50);
  // The language model arrives pretrained and the SLV can only add which
  // colour the sentence names, so the factor is on the loss above the floor.
  const double floor = template_entropy_per_token();
  std::printf("language loss floor (template entropy) %.4f\n", floor);
  EXPECT_LT(last.language - floor, (first.language - floor) / 2);

  if (std::getenv("LEARNING_VERBOSE")) {
    for (int i = 0; i < 8; ++i) {
      std::printf("train slv %d (behaviour %d):", i, behaviour[i]);
      for (int k = 0; k < 5; ++k) std::printf(" %.3f", trainer.sequence_slvs().data[i * 5 + k]);
      std::printf("\n");
    }
  }
  // 3. Error regression on held-out instructions and new layouts: its SLV
  // must lie nearer the mean training SLV of the named behaviour than the other's.
  Eigen::MatrixXf centroids = Eigen::MatrixXf::Zero(2, 5);
  for (int i = 0; i < 8; ++i)
    centroids.row(behaviour[i]) += trainer.sequence_slvs().matrix(8, 5).row(i) / 4;
  const ErOptions er;  // the defaults: 10 iterations, learning rate 0.05, gradient norm <= 1
  int right = 0;
  for (int trial = 0; trial < 10; ++trial) {
    const int target = trial % 2;
    const Layout l = random_layout(rng);
    ErInput input{Tensor({3, kSize, kSize}), Tensor({3, kSize, kSize}), Tensor({3, kSize, kSize}),
                  Tensor({8}),
                  tokens(fill(kHeldOutTemplates[trial / 2 % 2], target ? "blue" : "red"))};
    render(l, 0, input.image.ptr(), input.mask_b.ptr(), input.mask_c.ptr());
    joints_following(l, target, 0, input.joints.ptr());
    const ErResult r = error_regression(model, input, er);
    Index nearest = 0;
    (centroids.rowwise() - r.slv.matrix(1, 5).row(0)).rowwise().squaredNorm().minCoeff(&nearest);
    right += nearest == target;
    if (std::getenv("LEARNING_VERBOSE")) {
      std::printf("trial %d target %d nearest %ld slv", trial, target, (long)nearest);
      for (int k = 0; k < 5; ++k) std::printf(" %.3f", r.slv.data[k]);
      std::printf(" | loss");
      for (const float v : r.losses) std::printf(" %.3f", v);
      std::printf("\n");
    }
  }
  std::printf("error regression picked the right behaviour in %d of 10 held-out cases\n", right);
  EXPECT_GE(right, 9);
}

}  // namespace
}  // namespace slv
