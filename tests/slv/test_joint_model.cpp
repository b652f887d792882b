// The joint model: Table I's shapes and sizes, the training losses, the
// agreement of the training path with the control step (teacher-forced and
// fed its own predictions), which parameters receive gradients, and the
// transformer's attention weights reported for analysis.
#include <gtest/gtest.h>

#include <cmath>

#include "slv/joint_model.h"
#include "small_models.h"

namespace slv {
namespace {

using testing_models::small_joint_config;

Tensor random_frames(Shape shape, Rng& rng) {
  return uniform(std::move(shape), 0.1f, 0.9f, rng);
}

SequenceBatch random_batch(const JointConfig& c, Index b, Index t, Rng& rng) {
  const Index s = c.satrrnn.image_size;
  SequenceBatch batch;
  batch.images = random_frames({b, t, 3, s, s}, rng);
  batch.masks_b = random_frames({b, t, 3, s, s}, rng);
  batch.masks_c = random_frames({b, t, 3, s, s}, rng);
  batch.joints = random_frames({b, t, c.satrrnn.joints}, rng);
  for (Index i = 0; i < b; ++i) {
    batch.lengths.push_back(t - i);  // the second sequence is one frame shorter (padded)
    batch.instructions.push_back({5, 9, static_cast<int>(3 + i), 17});
  }
  batch.instructions[0].push_back(2);  // instructions of different lengths
  return batch;
}

TEST(JointModel, StagesHaveTheShapesOfTableI) {
  const JointConfig c = small_joint_config();
  Rng rng(1);
  JointModel model(c, rng);
  const Var image(random_frames({2, 3, 64, 64}, rng)), joints(random_frames({2, 8}, rng));
  const Var points = model.satrrnn().extract_points(image, image);
  EXPECT_EQ(model.satrrnn().extract_features(image).shape(), (Shape{2, 6, 58, 58}));
  EXPECT_EQ(points.shape(), (Shape{2, 6, 2}));
  EXPECT_GE(points.value().data.minCoeff(), 0.0f);
  EXPECT_LE(points.value().data.maxCoeff(), 1.0f);
  EXPECT_EQ(model.satrrnn().attend(points, joints).shape(), (Shape{2, 140}));
  auto state = model.satrrnn().initial_state(2);
  const StepOutput out = model.step(image, image, image, joints, Var(Tensor({2, 5})), state, true);
  EXPECT_EQ(out.joints.shape(), (Shape{2, 8}));
  EXPECT_EQ(out.points.shape(), (Shape{2, 6, 2}));
  EXPECT_EQ(out.image.shape(), (Shape{2, 3, 64, 64}));
  EXPECT_EQ(state.size(), 3u);
  EXPECT_EQ(state[2].h.shape(), (Shape{2, 100}));
  auto state2 = model.satrrnn().initial_state(2);
  EXPECT_FALSE(
      model.step(image, image, image, joints, Var(Tensor({2, 5})), state2, false).image.defined());
}

TEST(JointModel, ParameterCountsFollowTableI) {
  Rng rng(1);
  JointModel model(small_joint_config(), rng);
  ParameterStore& p = model.parameters();
  auto conv = [](Index in, Index out) { return in * out * 9 + out; };
  EXPECT_EQ(p.count("satrrnn.image_encoder."), conv(3, 18) + conv(18, 36) + conv(36, 6));
  EXPECT_EQ(p.count("satrrnn.point_encoder_0."), conv(3, 9) + conv(9, 18) + conv(18, 3));
  EXPECT_EQ(p.count("satrrnn.point_encoder_1."), conv(3, 9) + conv(9, 18) + conv(18, 3));
  EXPECT_EQ(p.count("satrrnn.decoder."), conv(6, 18) + conv(18, 36) + conv(36, 3));
  // LSTM: 4H x (in + H) weights, 4H bias, layer norms 2 x 4H twice and 2 x H.
  auto lstm = [](Index in, Index h) { return 4 * h * (in + h) + 4 * h + 4 * 4 * h + 2 * h; };
  EXPECT_EQ(p.count("satrrnn.lstm."), lstm(140 + 100, 100) + 2 * lstm(100, 100));
  EXPECT_EQ(p.count("satrrnn.point_head."), 100 * 12 + 12);
  EXPECT_EQ(p.count("satrrnn.joint_head."), 100 * 8 + 8);
  EXPECT_EQ(p.count("satrrnn.joint_token."), 8 * 20 + 20 + 2 * 20);
  EXPECT_EQ(p.count("satrrnn.point_token."), 2 * 20 + 20 + 2 * 20);
  // Transformer layer: attention 4 * (20*20 + 20), FFN 20*80 + 80 + 80*20 + 20, two norms.
  EXPECT_EQ(p.count("satrrnn.transformer."),
            4 * (4 * (20 * 20 + 20) + (20 * 80 + 80 + 80 * 20 + 20) + 4 * 20));
  // SLV connectors: 5 -> 100 -> 100 (second layer normalised); 5 -> 16 -> 16, then 2 blocks of 16
  // x 16.
  EXPECT_EQ(p.count("slv.motion."), (5 * 100 + 100) + (100 * 100 + 100 + 200));
  EXPECT_EQ(p.count("slv.language."), (5 * 16 + 16) + (16 * 16 + 16 + 32));
  EXPECT_EQ(p.count("slv.language_block."), 2 * (16 * 16 + 16));
}

TEST(JointModel, TrainingLossesAreFiniteAndReachEveryTrainableWeightButTheFrozenRwkv) {
  const JointConfig c = small_joint_config();
  Rng rng(2);
  JointModel model(c, rng);
  model.parameters().set_frozen("rwkv.", true);
  const SequenceBatch batch = random_batch(c, 2, 4, rng);
  Var slv(normal({2, 5}, 0.5f, rng), true);
  Tape tape;
  Losses l;
  {
    Recording on(tape);
    l = model.losses(batch, slv);
  }
  for (const Var& v : {l.joint, l.image, l.point, l.language, l.total}) {
    EXPECT_TRUE(std::isfinite(v.value().data[0]));
    EXPECT_GT(v.value().data[0], 0.0f);
  }
  const float expected = l.joint.value().data[0] +
                         0.1f * (l.image.value().data[0] + l.point.value().data[0]) +
                         0.1f * l.language.value().data[0];
  EXPECT_NEAR(l.total.value().data[0], expected, 1e-5f * expected);
  tape.backward(l.total);
  EXPECT_TRUE(slv.has_grad());
  EXPECT_GT(slv.grad().data.abs().maxCoeff(), 0.0f);
  for (Parameter* p : model.parameters().all()) {
    const bool rwkv = p->name().rfind("rwkv.", 0) == 0;
    EXPECT_EQ(p->var().has_grad(), !rwkv) << p->name();
  }
}

// The joint loss of running `batch` (every sequence 4 frames) through the control step frame by
// frame, each step's input joints mixed with the step before's output as `feedback` asks, except
// at the multiples of `reset` (if not 0).
double control_joint_loss(const JointModel& model, const SequenceBatch& batch,
                          const Tensor& slv_values, float feedback, int reset = 0) {
  auto state = model.satrrnn().initial_state(2);
  const Index s = 64, frame = 3 * s * s;
  double squared = 0;
  Tensor previous;
  for (Index t = 0; t < 3; ++t) {
    Tensor img({2, 3, s, s}), mb({2, 3, s, s}), mc({2, 3, s, s}), j({2, 8});
    for (Index b = 0; b < 2; ++b) {
      img.data.segment(b * frame, frame) = batch.images.data.segment((b * 4 + t) * frame, frame);
      mb.data.segment(b * frame, frame) = batch.masks_b.data.segment((b * 4 + t) * frame, frame);
      mc.data.segment(b * frame, frame) = batch.masks_c.data.segment((b * 4 + t) * frame, frame);
      j.data.segment(b * 8, 8) = batch.joints.data.segment((b * 4 + t) * 8, 8);
    }
    if (t > 0 && (reset == 0 || t % reset != 0))
      j.data = (1 - feedback) * j.data + feedback * previous.data;
    const StepOutput out =
        model.step(Var(img), Var(mb), Var(mc), Var(j), Var(slv_values), state, false);
    for (Index b = 0; b < 2; ++b) {
      const Eigen::ArrayXf target = batch.joints.data.segment((b * 4 + t + 1) * 8, 8);
      squared += (out.joints.value().data.segment(b * 8, 8) - target).square().cast<double>().sum();
    }
    previous = out.joints.value();
  }
  return squared / (2 * 3 * 8);
}

TEST(JointModel, TrainingPredictionsEqualStepByStepControlFedAsTheFeedbackAndItsResetSay) {
  const JointConfig c = small_joint_config();
  Rng rng(3);
  JointModel model(c, rng);
  SequenceBatch batch = random_batch(c, 2, 4, rng);
  batch.lengths = {4, 4};
  const Tensor slv_values = normal({2, 5}, 0.5f, rng);
  double teacher_forced = 0, closed = 0;
  for (float f : {0.0f, 0.3f, 1.0f}) {
    batch.joint_feedback = f;
    closed = model.losses(batch, Var(slv_values)).joint.value().data[0];
    EXPECT_NEAR(closed, control_joint_loss(model, batch, slv_values, f), 1e-6) << f;
    if (f == 0) teacher_forced = closed;
    if (f > 0) {
      EXPECT_GT(std::abs(closed - teacher_forced), 1e-6) << f;
    }
  }
  // Fully closed, the input joints after the first frame are never read.
  batch.input_joints = batch.joints;
  batch.input_joints.data.segment(8, 16).setConstant(0.5f);  // sequence 0, frames 1 and 2
  EXPECT_EQ(model.losses(batch, Var(slv_values)).joint.value().data[0], closed);
  // With a reset every 2 steps, frame 2 is fed as recorded and frame 1 the prediction.
  batch.input_joints = batch.joints;
  batch.joint_feedback_reset = 2;
  const double reset = model.losses(batch, Var(slv_values)).joint.value().data[0];
  EXPECT_NEAR(reset, control_joint_loss(model, batch, slv_values, 1, 2), 1e-6);
  EXPECT_GT(std::abs(reset - closed), 1e-6);
  batch.input_joints.data.segment(8, 8).setConstant(0.5f);  // sequence 0, frame 1: not read
  EXPECT_EQ(model.losses(batch, Var(slv_values)).joint.value().data[0], reset);
  batch.input_joints.data.segment(16, 8).setConstant(0.5f);  // frame 2: read
  EXPECT_NE(model.losses(batch, Var(slv_values)).joint.value().data[0], reset);
  batch.input_joints = batch.joints;
  batch.joint_feedback_reset = 1;  // every step as recorded: teacher forcing, step by step
  EXPECT_NEAR(model.losses(batch, Var(slv_values)).joint.value().data[0], teacher_forced, 1e-6);
  batch.joint_feedback_reset = -1;
  EXPECT_THROW(model.losses(batch, Var(slv_values)), std::invalid_argument);
  batch.joint_feedback_reset = 0;
  batch.joint_feedback = 1.5f;
  EXPECT_THROW(model.losses(batch, Var(slv_values)), std::invalid_argument);
}

TEST(JointModel, JointFeedbackGradientMatchesFiniteDifferences) {
  const JointConfig c = small_joint_config();
  Rng rng(5);
  JointModel model(c, rng);
  SequenceBatch batch = random_batch(c, 2, 4, rng);
  batch.joint_feedback = 1;
  const Tensor slv_values = normal({2, 5}, 0.5f, rng);
  Var slv(slv_values, true);
  Tape tape;
  Var loss;
  {
    Recording on(tape);
    loss = model.losses(batch, slv).joint;
  }
  tape.backward(loss);
  // The SLV reaches the loss also through the predictions fed to the next steps: a backward pass
  // that stopped at the fed joints is 4.6 % off the central differences here, this one 0.05 %.
  // (Smaller steps meet the kinks of the leaky ReLUs less often; 1e-3 is stable from 3e-3 to 3e-4.)
  const float eps = 1e-3f;
  double error = 0, norm = 0;
  for (Index i = 0; i < slv_values.numel(); ++i) {
    Tensor up = slv_values, down = slv_values;
    up.data[i] += eps;
    down.data[i] -= eps;
    const double quotient = (model.losses(batch, Var(up)).joint.value().data[0] -
                             model.losses(batch, Var(down)).joint.value().data[0]) /
                            (2.0 * eps);
    error += std::pow(slv.grad().data[i] - quotient, 2);
    norm += quotient * quotient;
  }
  EXPECT_LT(std::sqrt(error / norm), 0.01);
}

TEST(JointModel, PaddedFramesDoNotChangeTheLosses) {
  const JointConfig c = small_joint_config();
  Rng rng(4);
  JointModel model(c, rng);
  SequenceBatch batch = random_batch(c, 2, 4, rng);  // sequence 1 has 3 valid frames
  const Var slv(normal({2, 5}, 0.5f, rng));
  const Losses before = model.losses(batch, slv);
  const Index frame = 3 * 64 * 64;
  batch.images.data.segment((1 * 4 + 3) * frame, frame).setConstant(0.5f);
  batch.joints.data.segment((1 * 4 + 3) * 8, 8).setConstant(0.2f);
  const Losses after = model.losses(batch, slv);
  EXPECT_EQ(before.joint.value().data[0], after.joint.value().data[0]);
  EXPECT_EQ(before.image.value().data[0], after.image.value().data[0]);
  EXPECT_EQ(before.point.value().data[0], after.point.value().data[0]);
}

// A tiny layer (width 4, two heads of width 2, three tokens): the reported
// weights are softmax(q k^T / sqrt(2)) per head, computed here by hand in
// double from the layer's own projection, and reporting them changes nothing.
TEST(TransformerLayer, ReportsTheSoftmaxWeightsOfItsSelfAttention) {
  constexpr Index kBatch = 2, kTokens = 3, kWidth = 4, kHead = 2;
  Rng rng(7);
  ParameterStore store;
  nn::TransformerLayer layer(store, "t", kWidth, 2, 8, 0.3f, rng);
  layer.attention.b_qkv.mutable_value() = uniform({3 * kWidth}, -0.5f, 0.5f, rng);
  const Var x(uniform({kBatch, kTokens, kWidth}, -1.0f, 1.0f, rng));

  Tensor probabilities;
  const Var reported = layer.forward(x, &probabilities);
  ASSERT_EQ(probabilities.shape, (Shape{kBatch, 2, kTokens, kTokens}));
  EXPECT_TRUE((reported.value().data == layer.forward(x).value().data).all());

  const Tensor& w = layer.attention.w_qkv.value();  // [3D, D]: q, k, v rows
  const Tensor& b = layer.attention.b_qkv.value();
  const auto project = [&](Index n, Index t, Index row) {  // row of x W^T + b
    double v = b.data[row];
    for (Index i = 0; i < kWidth; ++i)
      v += double(w.data[row * kWidth + i]) * x.value().data[(n * kTokens + t) * kWidth + i];
    return v;
  };
  for (Index n = 0; n < kBatch; ++n) {
    for (Index h = 0; h < 2; ++h) {
      for (Index i = 0; i < kTokens; ++i) {
        std::vector<double> scores(kTokens);
        double total = 0, reported_total = 0;
        for (Index j = 0; j < kTokens; ++j) {
          for (Index c = 0; c < kHead; ++c)
            scores[j] += project(n, i, h * kHead + c) * project(n, j, kWidth + h * kHead + c);
          scores[j] = std::exp(scores[j] / std::sqrt(double(kHead)));
          total += scores[j];
        }
        for (Index j = 0; j < kTokens; ++j) {
          const float p = probabilities.data[((n * 2 + h) * kTokens + i) * kTokens + j];
          EXPECT_NEAR(p, scores[j] / total, 1e-6) << n << " " << h << " " << i << " " << j;
          reported_total += p;
        }
        EXPECT_NEAR(reported_total, 1.0, 1e-6);
      }
    }
  }
}

// The control step reports each of the four layers' weights over the 7 tokens
// (joints, then the 6 points), rows summing to 1, and predicts the same as
// without them.
TEST(JointModel, StepReportsTheTransformersAttentionWithoutChangingItsOutput) {
  const JointConfig c = small_joint_config();
  Rng rng(3);
  JointModel model(c, rng);
  const Var image(random_frames({2, 3, 64, 64}, rng)), joints(random_frames({2, 8}, rng));
  const Var slv(uniform({2, 5}, -1.0f, 1.0f, rng));
  auto plain_state = model.satrrnn().initial_state(2), traced_state = plain_state;
  std::vector<Tensor> attention;
  const StepOutput plain = model.step(image, image, image, joints, slv, plain_state, false);
  const StepOutput traced =
      model.step(image, image, image, joints, slv, traced_state, false, &attention);
  EXPECT_TRUE((plain.joints.value().data == traced.joints.value().data).all());
  EXPECT_TRUE((plain.points.value().data == traced.points.value().data).all());
  EXPECT_TRUE((plain_state[2].h.value().data == traced_state[2].h.value().data).all());
  ASSERT_EQ(attention.size(), size_t(c.satrrnn.transformer_layers));
  for (const Tensor& layer : attention) {
    ASSERT_EQ(layer.shape, (Shape{2, 4, 7, 7}));
    const Eigen::ArrayXf rows = layer.matrix(2 * 4 * 7, 7).rowwise().sum().array();
    EXPECT_LT((rows - 1.0f).abs().maxCoeff(), 1e-5f);
    EXPECT_GE(layer.data.minCoeff(), 0.0f);
  }
}

}  // namespace
}  // namespace slv
