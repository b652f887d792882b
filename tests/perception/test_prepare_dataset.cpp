// Data preparation: the prepared frames are exactly what serving computes from the same image and
// instruction (model_images of predict_masks), images and joints are mapped to [0.1, 0.9] (joints
// over their recorded range with a margin, within their limits), every sequence carries the
// training paraphrases of its task, and an unknown task is refused.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "perception/prepare_dataset.h"
#include "text/paraphrase.h"

namespace slv {
namespace {

// Two frames of a table with a red and a blue square; the second frame moves the red one.
Demonstration demonstration(const std::string& task, const std::string& cube,
                            const std::string& base) {
  Demonstration d;
  d.episode = {{"task", task}, {"cube", cube}};
  if (!base.empty()) d.episode["base"] = base;
  d.instruction =
      task == "stack" ? "Stack the " + cube + " cube to the " + base : "Lift the " + cube + " cube";
  d.joints = Tensor::of({2, 2}, {-1, 0, 1, 0.04f});
  d.images = Tensor(Shape{2, 64, 64, 3});
  for (Index f = 0; f < 2; ++f) {
    for (Index i = 0; i < 64 * 64; ++i) {
      const Index x = i % 64, y = i / 64;
      float rgb[3] = {230, 210, 180};
      if (y >= 30 && y < 35 && x >= 10 + 5 * f && x < 15 + 5 * f)
        rgb[0] = 200, rgb[1] = 50, rgb[2] = 40;
      if (y >= 30 && y < 35 && x >= 40 && x < 45) rgb[0] = 40, rgb[1] = 70, rgb[2] = 210;
      for (Index c = 0; c < 3; ++c) d.images.data[(f * 64 * 64 + i) * 3 + c] = rgb[c];
    }
  }
  return d;
}

DemonstrationSet two_sequences() {
  DemonstrationSet set;
  set.joint_names = {"a", "gripper"};
  set.joint_lower = {-1, 0};
  set.joint_upper = {1, 0.04};
  set.sequences = {demonstration("lift", "red", ""), demonstration("stack", "red", "blue")};
  return set;
}

Image frame_of(const Demonstration& d, Index f) {
  Image image{64, 64, std::vector<uint8_t>(64 * 64 * 3)};
  for (size_t i = 0; i < image.rgb.size(); ++i)
    image.rgb[i] = uint8_t(d.images.data[f * 64 * 64 * 3 + Index(i)]);
  return image;
}

TEST(PrepareDataset, FramesAreWhatServingComputesFromTheSameImageAndInstruction) {
  const DemonstrationSet set = two_sequences();
  PrepareReport report;
  const std::vector<DatasetSequence> prepared = prepare_dataset(set, MaskOptions{}, &report);
  ASSERT_EQ(prepared.size(), 2u);
  EXPECT_EQ(report.frames, 4);
  EXPECT_EQ(report.rules[MaskRule::SingleRegion], 2);
  EXPECT_EQ(report.rules[MaskRule::NamedColours], 2);
  const Normalisation n = demonstration_normalisation(set);
  for (size_t s = 0; s < 2; ++s) {
    for (Index f = 0; f < 2; ++f) {
      const ModelImages m = model_images(
          predict_masks(frame_of(set.sequences[s], f), set.sequences[s].instruction), n);
      const Index values = 3 * 64 * 64;
      EXPECT_TRUE((prepared[s].images.data.segment(f * values, values) == m.image.data).all());
      EXPECT_TRUE((prepared[s].masks_b.data.segment(f * values, values) == m.masked_b.data).all());
      EXPECT_TRUE((prepared[s].masks_c.data.segment(f * values, values) == m.masked_c.data).all());
    }
  }
}

TEST(PrepareDataset, ImagesAndJointsAreMappedToTheModelsRange) {
  const std::vector<DatasetSequence> prepared = prepare_dataset(two_sequences(), MaskOptions{});
  const DatasetSequence& s = prepared[0];
  EXPECT_EQ(s.images.shape, (Shape{2, 3, 64, 64}));
  // Channels first: the red channel of the table pixel (0, 0) is 230.
  EXPECT_FLOAT_EQ(s.images.data[0], 0.1f + 0.8f * 230 / 255);
  EXPECT_FLOAT_EQ(s.images.data[64 * 64], 0.1f + 0.8f * 210 / 255);
  // Outside its mask a masked image is black, at the low end.
  EXPECT_FLOAT_EQ(s.masks_b.data[0], 0.1f);
  EXPECT_FLOAT_EQ(s.masks_b.data[32 * 64 + 12], 0.1f + 0.8f * 200 / 255) << "the red square";
  EXPECT_FLOAT_EQ(s.masks_b.data[32 * 64 + 42], 0.1f) << "the blue square is not shown";
  // Joints: lower bound -> 0.1, upper -> 0.9.
  EXPECT_FLOAT_EQ(s.joints.data[0], 0.1f);
  EXPECT_FLOAT_EQ(s.joints.data[1], 0.1f);
  EXPECT_FLOAT_EQ(s.joints.data[2], 0.9f);
  EXPECT_FLOAT_EQ(s.joints.data[3], 0.9f);
}

TEST(PrepareDataset, JointBoundsAreTheRecordedRangeWidenedWithinTheLimits) {
  DemonstrationSet set = two_sequences();
  set.joint_names = {"a", "b", "still"};
  set.joint_lower = {-3, -1, -2};
  set.joint_upper = {3, 1, 2};
  set.sequences[0].joints = Tensor::of({2, 3}, {-0.5f, 0.0f, 0.3f, 0.5f, 0.9f, 0.3f});
  set.sequences[1].joints = Tensor::of({1, 3}, {0.1f, 0.2f, 0.3f});
  const Normalisation n = demonstration_normalisation(set);
  ASSERT_EQ(n.joint_min.size(), 3u);
  // a: -0.5 .. 0.5 widened by 0.2 of its width; b: 0 .. 0.9 widened, then cut at its limit 1.
  EXPECT_NEAR(n.joint_min[0], -0.5 - kRecordedRangeMargin, 1e-6);
  EXPECT_NEAR(n.joint_max[0], 0.5 + kRecordedRangeMargin, 1e-6);
  EXPECT_NEAR(n.joint_min[1], -0.9 * kRecordedRangeMargin, 1e-6);
  EXPECT_FLOAT_EQ(n.joint_max[1], 1.0f);
  // A joint that never moves keeps its limits, so normalising it stays defined.
  EXPECT_FLOAT_EQ(n.joint_min[2], -2.0f);
  EXPECT_FLOAT_EQ(n.joint_max[2], 2.0f);
}

TEST(PrepareDataset, EachSequenceCarriesTheTrainingParaphrasesOfItsTask) {
  const std::vector<DatasetSequence> prepared = prepare_dataset(two_sequences(), MaskOptions{});
  const std::vector<Paraphrase> stack =
      generate_paraphrases({InstructionTask::Stack, "red", "blue"}, ParaphraseSplit::Train);
  ASSERT_EQ(prepared[1].instructions.size(), stack.size());
  EXPECT_EQ(prepared[1].instructions[0], "Stack the red cube to the blue");
  EXPECT_EQ(prepared[1].instructions.back(), stack.back().text);
}

TEST(PrepareDataset, AnEpisodeWithoutAKnownTaskIsRefused) {
  DemonstrationSet set = two_sequences();
  set.sequences[1].file = "seq_001.safetensors";
  set.sequences[1].episode["task"] = "juggle";
  EXPECT_THAT([&] { prepare_dataset(set, MaskOptions{}); },
              testing::ThrowsMessage<std::runtime_error>(testing::HasSubstr("unknown task")));
  set.sequences[1].episode.erase("task");
  EXPECT_THAT([&] { prepare_dataset(set, MaskOptions{}); },
              testing::ThrowsMessage<std::runtime_error>(
                  testing::HasSubstr("seq_001.safetensors: the episode has no \"task\"")));
}

}  // namespace
}  // namespace slv
