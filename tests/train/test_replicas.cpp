// A batch run as parts on copies of the model: the gradient and the loss terms are the whole
// batch's (padded, with the joint feedback of the recipe) on one thread and on two, each step
// starts from clean gradients, parts must be single sequences, and an error in a part reaches the
// caller and leaves no gradient behind.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

#include "autodiff/ops.h"
#include "small_models.h"
#include "train/replicas.h"

namespace slv {
namespace {

using testing_models::small_joint_config;

// Two sequences of 4 and 3 frames padded to 4, with instructions of 5 and 4 tokens.
SequenceBatch padded_batch(const JointConfig& c, Rng& rng) {
  const Index b = 2, t = 4, s = c.satrrnn.image_size;
  SequenceBatch batch;
  batch.images = uniform({b, t, 3, s, s}, 0.1f, 0.9f, rng);
  batch.masks_b = uniform({b, t, 3, s, s}, 0.1f, 0.9f, rng);
  batch.masks_c = uniform({b, t, 3, s, s}, 0.1f, 0.9f, rng);
  batch.joints = uniform({b, t, c.satrrnn.joints}, 0.1f, 0.9f, rng);
  batch.lengths = {4, 3};
  batch.instructions = {{5, 9, 3, 17, 2}, {5, 9, 4, 17}};
  batch.joint_feedback = 1;
  batch.joint_feedback_reset = 2;
  return batch;
}

// Sequence `i` of a padded batch as a batch of one, without its padding.
SequenceBatch sequence_of(const SequenceBatch& batch, Index i) {
  const Index length = batch.lengths[i];
  const auto rows = [&](const Tensor& t) {
    const Index per_frame = t.numel() / (t.shape[0] * t.shape[1]);
    Shape shape = t.shape;
    shape[0] = 1;
    shape[1] = length;
    return Tensor(shape, t.data.segment(i * t.shape[1] * per_frame, length * per_frame));
  };
  SequenceBatch part{rows(batch.images),
                     rows(batch.masks_b),
                     rows(batch.masks_c),
                     rows(batch.joints),
                     Tensor(),
                     Tensor(),
                     {length},
                     {batch.instructions[i]}};
  part.joint_feedback = batch.joint_feedback;
  part.joint_feedback_reset = batch.joint_feedback_reset;
  return part;
}

std::map<std::string, Tensor> gradients(const std::vector<Parameter*>& trained) {
  std::map<std::string, Tensor> out;
  for (Parameter* p : trained) {
    if (p->var().has_grad()) out[p->name()] = p->var().grad();
  }
  return out;
}

void expect_close(const std::map<std::string, Tensor>& got,
                  const std::map<std::string, Tensor>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (const auto& [name, w] : want) {
    const Tensor& g = got.at(name);
    // Sums over thousands of pixels round differently: an absolute floor of 1e-5 covers the
    // bias before a spatial softmax, whose gradient is zero but for rounding.
    EXPECT_LT((g.data - w.data).abs().maxCoeff(), 1e-5f + 1e-4f * w.data.abs().maxCoeff()) << name;
  }
}

// A model, an SLV table of two rows and a padded batch of two sequences.
struct TwoSequences {
  JointConfig c = small_joint_config();
  Rng rng{3};
  JointModel model{c, rng};
  Parameter slvs{"slv.table", normal({2, c.slv.dim}, 0.5f, rng)};
  SequenceBatch batch = padded_batch(c, rng);
};

TEST(ModelReplicas, PartsGiveTheLossAndGradientOfTheWholeBatch) {
  TwoSequences s;
  JointModel& model = s.model;
  const SequenceBatch& batch = s.batch;
  const std::vector<Parameter*> trained = joint_training_parameters(model.parameters(), &s.slvs);

  Losses whole;
  Tape tape;
  {
    Recording on(tape);
    whole = model.losses(batch, ops::embedding(s.slvs.var(), {1, 0}));
  }
  tape.backward(whole.total);
  const std::map<std::string, Tensor> want = gradients(trained);
  ASSERT_GT(want.size(), 10u);
  for (Parameter* p : trained) p->var().zero_grad();

  ModelReplicas replicas(model, s.slvs, 2);
  const std::vector<SequenceBatch> parts{sequence_of(batch, 0), sequence_of(batch, 1)};
  const int threads = num_threads();
  // On one thread and on two; each step after the first starts from the copies' cleared
  // gradients.
  for (int step = 0; step < 4; ++step) {
    set_num_threads(1 + step % 2);
    const LossValues got = replicas.backward(parts, {1, 0});
    EXPECT_NEAR(got.total, whole.total.value().data[0], 1e-5);
    EXPECT_NEAR(got.joint, whole.joint.value().data[0], 1e-6);
    EXPECT_NEAR(got.image, whole.image.value().data[0], 1e-6);
    EXPECT_NEAR(got.point, whole.point.value().data[0], 1e-6);
    EXPECT_NEAR(got.language, whole.language.value().data[0], 1e-5);
    expect_close(gradients(trained), want);
    for (Parameter* p : trained) p->var().zero_grad();
  }
  set_num_threads(threads);
}

TEST(ModelReplicas, RefusePartsOfMoreThanOneSequenceOrMorePartsThanCopies) {
  TwoSequences s;
  ModelReplicas replicas(s.model, s.slvs, 1);
  const SequenceBatch& batch = s.batch;
  EXPECT_THROW(replicas.backward({batch}, {0}), std::invalid_argument);
  EXPECT_THROW(replicas.backward({sequence_of(batch, 0), sequence_of(batch, 1)}, {0, 1}),
               std::invalid_argument);
  EXPECT_THROW(replicas.backward({sequence_of(batch, 0)}, {0, 1}), std::invalid_argument);
}

// The failing part is the first, so the second finishes its backward on its copy: that gradient
// must not reach the next step.
TEST(ModelReplicas, AnErrorInAPartReachesTheCallerOnTwoThreadsAndLeavesNoGradientBehind) {
  TwoSequences s;
  const std::vector<Parameter*> trained = joint_training_parameters(s.model.parameters(), &s.slvs);
  ModelReplicas replicas(s.model, s.slvs, 2);
  const std::vector<SequenceBatch> parts{sequence_of(s.batch, 0), sequence_of(s.batch, 1)};
  std::vector<SequenceBatch> failing = parts;
  failing[0].instructions[0] = {5, s.c.rwkv.vocab + 7};  // a token outside the vocabulary
  const int threads = num_threads();
  set_num_threads(2);
  replicas.backward(parts, {0, 1});
  const std::map<std::string, Tensor> want = gradients(trained);
  for (Parameter* p : trained) p->var().zero_grad();
  EXPECT_THROW(replicas.backward(failing, {0, 1}), std::invalid_argument);
  for (Parameter* p : trained) p->var().zero_grad();  // the optimiser's zero_grad after a step
  replicas.backward(parts, {0, 1});
  set_num_threads(threads);
  const std::map<std::string, Tensor> got = gradients(trained);
  ASSERT_EQ(got.size(), want.size());
  for (const auto& [name, w] : want) EXPECT_TRUE((got.at(name).data == w.data).all()) << name;
}

}  // namespace
}  // namespace slv
