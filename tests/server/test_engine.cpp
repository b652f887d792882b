// The server's engine on a small random model: the error regression returns what the API
// promises (SLV, a loss per iteration, points in pixels, a decoded instruction), steps carry the
// LSTM state exactly as one uninterrupted run does (a traced step too, which also reports the
// transformer's attention), images of any size and client masks are taken, and requests that do
// not fit the model are refused with a message.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perception/prepare_dataset.h"
#include "server/engine.h"
#include "small_bundle.h"

namespace slv::server {
namespace {

using testing::HasSubstr;

// A table with a red and a blue square, at any size.
Image scene(int width, int height) {
  Image image{width, height, std::vector<uint8_t>(size_t(3) * width * height)};
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      uint8_t* p = &image.rgb[size_t(3 * (y * width + x))];
      p[0] = 230, p[1] = 210, p[2] = 180;
      if (y > height / 3 && y < height / 2 && x > width / 5 && x < width / 3)
        p[0] = 200, p[1] = 50, p[2] = 40;
      if (y > height / 3 && y < height / 2 && x > width / 2 && x < 2 * width / 3)
        p[0] = 40, p[1] = 70, p[2] = 210;
    }
  }
  return image;
}

RegressRequest regress_request() {
  return {"Lift the red cube", scene(64, 64), {0.1, -0.2, 0.3, 0.02}, std::nullopt, ErOptions{}};
}

TEST(Engine, RegressionReturnsTheSlvALossPerIterationPointsInPixelsAndTheDecodedText) {
  Engine engine(small_bundle());
  RegressRequest request = regress_request();
  request.er.iterations = 4;
  const RegressResult r = engine.regress(request);
  EXPECT_EQ(r.state.slv.size(), 5u);
  EXPECT_EQ(r.state.steps, 0);
  EXPECT_EQ(r.state.lstm_h.size(), 2u);
  EXPECT_EQ(r.losses.size(), 5u);  // before each of the 4 updates and after the last
  EXPECT_EQ(r.point_losses.size(), 5u);
  ASSERT_EQ(r.encoded_points.size(), 6u);
  for (const Point& p : r.encoded_points) {
    EXPECT_GE(p.x, 3.5);
    EXPECT_LE(p.x, 16 - 3.5);
    EXPECT_GE(p.y, 3.5);
    EXPECT_LE(p.y, 16 - 3.5);
  }
  EXPECT_EQ(r.mask_rule, MaskRule::SingleRegion);
  EXPECT_FALSE(r.client_masks);
  EXPECT_LE(r.decoded_instruction.size(), 32u * 8);
}

TEST(Engine, StepsThroughTheStateGiveTheSameTargetsAsOneUninterruptedRun) {
  Engine engine(small_bundle());
  const RegressResult r = engine.regress(regress_request());
  EpisodeState state = r.state;
  std::vector<std::vector<double>> targets;
  std::vector<double> joints = {0.1, -0.2, 0.3, 0.02};
  for (int t = 0; t < 3; ++t) {
    const StepResult s = engine.step(state, {scene(64, 64), joints, std::nullopt});
    EXPECT_EQ(s.step, t);
    EXPECT_EQ(s.predicted_points.size(), 6u);
    targets.push_back(s.joint_targets);
    joints = s.joint_targets;
  }
  EXPECT_EQ(state.steps, 3);

  // The same three steps straight on the model, the LSTM state kept in place.
  LoadedBundle bundle = small_bundle();
  bundle.model->parameters().set_frozen("", true);
  const Normalisation& n = bundle.info.normalisation;
  const ModelImages m = model_images(
      predict_masks(scene(64, 64), "Lift the red cube", Engine(small_bundle()).mask_options()), n);
  const auto batch = [](const Tensor& t) {
    Shape shape{1};
    shape.insert(shape.end(), t.shape.begin(), t.shape.end());
    return Var(Tensor(shape, t.data));
  };
  auto lstm = bundle.model->satrrnn().initial_state(1);
  Tensor slv(Shape{1, 5});
  for (int i = 0; i < 5; ++i) slv.data[i] = r.state.slv[size_t(i)];
  joints = {0.1, -0.2, 0.3, 0.02};
  for (int t = 0; t < 3; ++t) {
    Tensor j(Shape{1, 4});
    for (int k = 0; k < 4; ++k)
      j.data[k] = float(0.1 + 0.8 * (joints[size_t(k)] - n.joint_min[size_t(k)]) /
                                  (n.joint_max[size_t(k)] - n.joint_min[size_t(k)]));
    const StepOutput out = bundle.model->step(batch(m.image), batch(m.masked_b), batch(m.masked_c),
                                              Var(j), Var(slv), lstm, false);
    for (int k = 0; k < 4; ++k) {
      const double lo = n.joint_min[size_t(k)], hi = n.joint_max[size_t(k)];
      const double target = lo + (out.joints.value().data[k] - 0.1) * (hi - lo) / 0.8;
      // float rounding of the normalised value, times the 7.5 rad per unit of the widest joint
      EXPECT_NEAR(targets[size_t(t)][size_t(k)], target, 1e-5) << "step " << t << " joint " << k;
      joints[size_t(k)] = targets[size_t(t)][size_t(k)];
    }
  }
}

TEST(Engine, ATracedStepReportsTheAttentionPerLayerAndIsTheSameStep) {
  Engine engine(small_bundle());
  const RegressResult r = engine.regress(regress_request());
  EpisodeState plain = r.state, traced = r.state;
  const StepRequest request{scene(64, 64), {0.1, -0.2, 0.3, 0.02}, std::nullopt};
  StepTrace trace;
  const StepResult a = engine.step(plain, request);
  const StepResult b = engine.step(traced, request, &trace);
  EXPECT_EQ(a.joint_targets, b.joint_targets);
  EXPECT_EQ(plain.lstm_h, traced.lstm_h);
  ASSERT_EQ(trace.attention.size(), 1u);  // small_bundle: 1 layer of 2 heads, 7 tokens
  ASSERT_EQ(trace.attention[0].shape, (Shape{2, 7, 7}));
  for (Index row = 0; row < 14; ++row)
    EXPECT_NEAR(trace.attention[0].data.segment(row * 7, 7).sum(), 1.0f, 1e-5f);
}

TEST(Engine, TakesImagesOfAnySizeAndClientMasks) {
  Engine engine(small_bundle());
  RegressRequest request = regress_request();
  request.image = scene(160, 120);
  EXPECT_EQ(engine.regress(request).state.slv.size(), 5u);
  request.masks = ClientMasks{std::vector<uint8_t>(16 * 16, 1), std::vector<uint8_t>(16 * 16, 0)};
  const RegressResult r = engine.regress(request);
  EXPECT_TRUE(r.client_masks);
}

TEST(Engine, RefusesRequestsThatDoNotFitTheModel) {
  Engine engine(small_bundle());
  RegressRequest request = regress_request();
  request.joints = {0.1, 0.2};
  EXPECT_THAT([&] { engine.regress(request); }, testing::ThrowsMessage<InvalidRequest>(
                                                    HasSubstr("joints must have 4 values, got 2")));
  request = regress_request();
  request.masks = ClientMasks{std::vector<uint8_t>(64 * 64, 1), std::vector<uint8_t>(64 * 64, 1)};
  EXPECT_THAT([&] { engine.regress(request); },
              testing::ThrowsMessage<InvalidRequest>(HasSubstr("masks must have 16x16 values")));
  EpisodeState wrong;
  wrong.slv = {0, 0};
  EXPECT_THAT(
      [&] {
        engine.step(wrong, {scene(16, 16), {0, 0, 0, 0}, std::nullopt});
      },
      testing::ThrowsMessage<InvalidRequest>(HasSubstr("does not fit this model")));
}

TEST(Engine, RefusesABundleWithMalformedMaskSettings) {
  LoadedBundle bundle = small_bundle();
  bundle.info.mask_predictor = {{"threshold", 0.5}};
  EXPECT_THAT([&] { Engine engine(std::move(bundle)); },
              testing::ThrowsMessage<BundleError>(
                  HasSubstr("mask_predictor: mask options: unknown field")));
  LoadedBundle other = small_bundle();
  other.info.mask_predictor = {{"image_size", 64}};
  EXPECT_THAT([&] { Engine engine(std::move(other)); },
              testing::ThrowsMessage<BundleError>(HasSubstr("differs from the model's 16")));
}

}  // namespace
}  // namespace slv::server
