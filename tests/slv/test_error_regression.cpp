// Error regression: only the SLV moves, the loss it minimises falls, and the
// decoded instruction is the greedy continuation of the steered RWKV.
#include <gtest/gtest.h>

#include <algorithm>

#include "slv/error_regression.h"
#include "small_models.h"

namespace slv {
namespace {

struct Fixture {
  JointConfig config = testing_models::small_joint_config();
  Rng rng{21};
  std::unique_ptr<JointModel> model;
  ErInput input;
  Fixture() {
    model = std::make_unique<JointModel>(config, rng);
    // Give the per-block projections weight so the SLV reaches the RWKV.
    for (Parameter* p : model->parameters().all("slv.language_block."))
      p->value() = normal(p->value().shape, 0.3f, rng);
    input.image = uniform({3, 64, 64}, 0.1f, 0.9f, rng);
    input.mask_b = uniform({3, 64, 64}, 0.1f, 0.9f, rng);
    input.mask_c = uniform({3, 64, 64}, 0.1f, 0.9f, rng);
    input.joints = uniform({8}, 0.1f, 0.9f, rng);
    input.instruction = {4, 11, 7, 29};
  }
};

TEST(ErrorRegression, MovesOnlyTheSlvAndLowersItsLoss) {
  Fixture f;
  f.model->parameters().set_frozen("rwkv.", true);  // as in joint training: only the RWKV frozen
  const std::map<std::string, Tensor> before = f.model->parameters().values();
  ErOptions options;
  const ErResult r = error_regression(*f.model, f.input, options);
  ASSERT_EQ(r.losses.size(), 11u);  // before each of the 10 updates, and after the last
  EXPECT_LT(r.losses.back(), r.losses.front());
  EXPECT_NEAR(r.losses[3], r.point_losses[3] + r.language_losses[3], 1e-5f);
  EXPECT_GT(r.slv.data.abs().maxCoeff(), 0.0f);
  EXPECT_EQ(r.encoded_points.shape, (Shape{6, 2}));
  for (Parameter* p : f.model->parameters().all()) {
    EXPECT_FALSE(p->var().has_grad()) << p->name() << " got a weight gradient";
    EXPECT_TRUE((p->value().data == before.at(p->name()).data).all()) << p->name() << " changed";
    EXPECT_EQ(p->frozen(), p->name().rfind("rwkv.", 0) == 0) << p->name() << " flag not restored";
  }
}

TEST(ErrorRegression, ZeroIterationsLeavesTheSlvAtZero) {
  Fixture f;
  ErOptions options;
  options.iterations = 0;
  const ErResult r = error_regression(*f.model, f.input, options);
  EXPECT_EQ(r.losses.size(), 1u);
  EXPECT_TRUE((r.slv.data == 0.0f).all());
}

// RAdam's first step is lr times the gradient, so after one iteration the
// SLV's length is lr times the clipped gradient's norm.
TEST(ErrorRegression, ClipsTheGradientNorm) {
  for (const double max_norm : {1e-3, 0.0}) {
    Fixture f;
    ErOptions options;
    options.iterations = 1;
    options.learning_rate = 0.5;
    options.max_gradient_norm = max_norm;
    const double length = error_regression(*f.model, f.input, options).slv.data.matrix().norm();
    if (max_norm > 0) {
      EXPECT_NEAR(length, 0.5 * max_norm, 1e-6);
    } else {
      EXPECT_GT(length, 0.5 * 1e-2);  // unclipped, the gradient here is longer than 1e-2
    }
  }
}

TEST(ErrorRegression, KeepsTheRunFromTheStartThatEndsLowest) {
  Fixture f;
  ErOptions options;
  options.iterations = 3;
  options.starts = {{1, -1, 0.5f, 0, 2}, {-0.3f, 0.2f, 0.1f, -2, 0}};
  const ErResult r = error_regression(*f.model, f.input, options);
  ASSERT_EQ(r.start_losses.size(), 3u);
  const auto lowest = std::min_element(r.start_losses.begin(), r.start_losses.end());
  EXPECT_EQ(r.start, lowest - r.start_losses.begin());
  EXPECT_EQ(r.losses.back(), *lowest);
  EXPECT_EQ(r.losses.size(), 4u);
  // Each run is the plain regression from its start: the kept one from zero is the default's.
  ErOptions from_zero = options;
  from_zero.starts.clear();
  const ErResult zero = error_regression(*f.model, f.input, from_zero);
  ASSERT_EQ(zero.start_losses.size(), 1u);
  EXPECT_EQ(zero.start_losses[0], r.start_losses[0]);
  EXPECT_EQ(zero.start, 0);
}

TEST(ErrorRegression, WithoutIterationsTheSlvStaysZeroWhateverTheStarts) {
  Fixture f;
  ErOptions options;
  options.iterations = 0;
  options.starts = {{3, 3, 3, 3, 3}, {-1, 0.5f, 0, 0, 1}};
  const ErResult r = error_regression(*f.model, f.input, options);
  EXPECT_TRUE((r.slv.data == 0.0f).all());
  EXPECT_EQ(r.start_losses.size(), 1u);
  options.iterations = 1;
  options.starts = {{1, 2}};
  EXPECT_THROW(error_regression(*f.model, f.input, options), std::invalid_argument);
}

// With a cap below every token's loss, each token counts as the cap: the language term is the
// cap whatever the SLV, and only the point term moves it.
TEST(ErrorRegression, TokenLossCapBoundsTheLanguageTerm) {
  Fixture f;
  ErOptions options;
  options.iterations = 2;
  options.token_loss_cap = 1e-3;
  const ErResult r = error_regression(*f.model, f.input, options);
  for (float l : r.language_losses) EXPECT_NEAR(l, 1e-3f, 1e-6f);
  options.token_loss_cap = 0;  // off
  EXPECT_GT(error_regression(*f.model, f.input, options).language_losses[0], 0.1f);
}

TEST(ErrorRegression, RejectsInputsOfTheWrongSize) {
  Fixture f;
  f.input.joints = Tensor({7});
  EXPECT_THROW(error_regression(*f.model, f.input, ErOptions{}), std::invalid_argument);
}

TEST(ErrorRegression, DecodingIsTheGreedyContinuationOfTheSteeredModel) {
  Fixture f;
  const Tensor slv = normal({5}, 1.0f, f.rng);
  const std::vector<int> decoded = decode_instruction(*f.model, slv, 6);
  // Recompute greedily with whole-prefix (sentence mode) forwards.
  const Var steer_slv(Tensor({1, 5}, slv.data));
  const auto steer = f.model->shared_latent().language_inputs(steer_slv);
  std::vector<int> prefix = {kEndOfText}, expected;
  for (int i = 0; i < 6; ++i) {
    const Tensor logits = f.model->rwkv().forward({prefix}, steer).value();
    Index best = 0;
    logits.data.tail(32).maxCoeff(&best);
    if (best == kEndOfText) break;
    expected.push_back(static_cast<int>(best));
    prefix.push_back(static_cast<int>(best));
  }
  EXPECT_EQ(decoded, expected);
}

}  // namespace
}  // namespace slv
