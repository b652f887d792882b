// Joint training: the losses fall, the RWKV stays put, a run resumed from a
// checkpoint continues exactly as the uninterrupted run (across a learning-rate
// milestone), training is the same on one thread and on two, the rate drops after the milestone,
// clipping bounds a step, sequences can share an SLV, and batches group sequences of similar
// length.
#include <gtest/gtest.h>
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>

#include "small_models.h"
#include "train/trainer.h"

namespace slv {
namespace {

using testing_models::small_joint_config;

// A bright square that slides right over a dark background, with a joint
// vector that follows it: learnable structure for a short run.
std::vector<TrainingSequence> sliding_squares(Rng& rng) {
  std::vector<TrainingSequence> data;
  for (int seq = 0; seq < 3; ++seq) {
    const Index frames = 5, s = 64;
    TrainingSequence t{
        Tensor::full({frames, 3, s, s}, 0.1f), Tensor(), Tensor(), Tensor({frames, 8}), {}};
    for (Index f = 0; f < frames; ++f) {
      const Index x0 = 8 + 8 * f + 4 * seq, y0 = 20 + 6 * seq;
      for (Index y = y0; y < y0 + 12; ++y)
        for (Index x = x0; x < x0 + 12; ++x) t.images.data[((f * 3 + seq) * s + y) * s + x] = 0.9f;
      t.joints.data.segment(f * 8, 8).setConstant(0.1f + 0.1f * f + 0.05f * seq);
    }
    t.masks_b = t.images;
    t.masks_c = t.images;
    t.instructions = {{3 + seq, 10, 11}, {3 + seq, 12}};
    data.push_back(std::move(t));
  }
  (void)rng;
  return data;
}

TEST(Trainer, ShortTrainingLowersTheLossAndLeavesTheRwkvAlone) {
  Rng rng(1);
  JointModel model(small_joint_config(), rng);
  const std::map<std::string, Tensor> before = model.parameters().values();
  TrainOptions options;
  options.batch_size = 2;
  options.learning_rate = 3e-3;
  Trainer trainer(model, sliding_squares(rng), options);
  const EpochStats first = trainer.run_epoch();
  EpochStats last;
  for (int e = 0; e < 14; ++e) last = trainer.run_epoch();
  EXPECT_EQ(last.epoch, 15);
  EXPECT_EQ(last.batches, 2);
  EXPECT_LT(last.total, 0.5 * first.total);
  EXPECT_LT(last.joint, 0.5 * first.joint);
  for (Parameter* p : model.parameters().all("rwkv.")) {
    EXPECT_TRUE((p->value().data == before.at(p->name()).data).all()) << p->name();
  }
  EXPECT_GT(trainer.sequence_slvs().data.abs().maxCoeff(), 0.0f);  // the SLVs learn too
}

TEST(Trainer, ResumingFromACheckpointContinuesBitForBit) {
  const std::string path = testing::TempDir() + "/trainer_checkpoint.safetensors";
  TrainOptions options;
  options.batch_size = 2;
  options.seed = 42;
  options.lr_milestone = 2;  // the resumed run crosses it
  Rng data_rng(5);
  const auto data = sliding_squares(data_rng);

  Rng rng_a(1);
  JointModel a(small_joint_config(), rng_a);
  Trainer straight(a, data, options);
  straight.run_epoch();
  straight.save_checkpoint(path);
  straight.run_epoch();
  const EpochStats expected = straight.run_epoch();

  Rng rng_b(999);  // a different initialisation: the checkpoint must overwrite it
  JointModel b(small_joint_config(), rng_b);
  Trainer resumed(b, data, options);
  // The RWKV is not in a joint checkpoint (it is frozen); copy it as a bundle would.
  for (Parameter* p : b.parameters().all("rwkv."))
    p->value() = a.parameters().at(p->name()).value();
  resumed.load_checkpoint(path);
  EXPECT_EQ(resumed.epochs_done(), 1);
  resumed.run_epoch();
  const EpochStats got = resumed.run_epoch();
  EXPECT_EQ(got.epoch, expected.epoch);
  EXPECT_EQ(got.total, expected.total);
  EXPECT_TRUE((resumed.sequence_slvs().data == straight.sequence_slvs().data).all());
  for (Parameter* p : a.parameters().all()) {
    EXPECT_TRUE((p->value().data == b.parameters().at(p->name()).value().data).all()) << p->name();
  }
  std::remove(path.c_str());
}

// The sequences of a batch run on one thread or on two (train/replicas.h) to the same bits. (A
// batch of one sequence gives its ops the threads, whose sums depend on their number, so every
// batch here has two.)
TEST(Trainer, TrainingIsTheSameOnOneThreadAndOnTwo) {
  if (omp_get_thread_limit() < 2) GTEST_SKIP() << "OpenMP allows one thread only";
  TrainOptions options;
  options.batch_size = 2;
  options.joint_feedback = 1;
  Rng data_rng(5);
  auto data = sliding_squares(data_rng);
  // A fourth sequence, one frame shorter, so that the parts' shares differ.
  TrainingSequence shorter = data[1];
  for (Tensor* t : {&shorter.images, &shorter.masks_b, &shorter.masks_c, &shorter.joints}) {
    t->shape[0] -= 1;
    t->data.conservativeResize(numel(t->shape));
  }
  data.push_back(shorter);
  const int threads = num_threads();
  std::vector<std::map<std::string, Tensor>> weights;
  std::vector<double> totals;
  for (int t : {1, 2}) {
    set_num_threads(t);
    Rng rng(1);
    JointModel model(small_joint_config(), rng);
    Trainer trainer(model, data, options);
    trainer.run_epoch();
    totals.push_back(trainer.run_epoch().total);
    weights.push_back(model.parameters().values());
  }
  set_num_threads(threads);
  EXPECT_EQ(totals[0], totals[1]);
  for (const auto& [name, w] : weights[0])
    EXPECT_TRUE((w.data == weights[1].at(name).data).all()) << name;
}

TEST(Trainer, EpochsAfterTheMilestoneTrainAtTheLowerRate) {
  TrainOptions options;
  options.batch_size = 3;
  options.learning_rate = 1e-3;
  options.lr_milestone = 1;
  options.lr_gamma = 1e-3;
  Rng rng(1);
  JointModel model(small_joint_config(), rng);
  Trainer trainer(model, sliding_squares(rng), options);
  EXPECT_EQ(trainer.learning_rate(1), 1e-3);
  EXPECT_EQ(trainer.learning_rate(2), 1e-3 * 1e-3);
  // One update per epoch: the second moves the weights by about a thousandth of the first.
  const auto moved = [&](const std::map<std::string, Tensor>& before) {
    double sum = 0;
    for (Parameter* p : model.parameters().all("satrrnn."))
      sum += double((p->value().data - before.at(p->name()).data).abs().sum());
    return sum;
  };
  const std::map<std::string, Tensor> start = model.parameters().values();
  trainer.run_epoch();
  const double first = moved(start);
  const std::map<std::string, Tensor> after_first = model.parameters().values();
  trainer.run_epoch();
  const double second = moved(after_first);
  EXPECT_GT(first, 0.0);
  EXPECT_LT(second, 0.01 * first);
  EXPECT_GT(second, 0.0);
}

// RAdam's first step is the learning rate times the gradient (momentum SGD while the variance is
// intractable), so an epoch of one step moves the trained values by exactly lr times its norm.
TEST(Trainer, ClippingBoundsTheStepAndTheEpochReportsTheNormBeforeIt) {
  const double lr = 1e-2;
  const auto one_step = [&](double max_norm, double* moved) {
    TrainOptions options;
    options.batch_size = 3;  // the three sequences: one step per epoch
    options.learning_rate = lr;
    options.max_gradient_norm = max_norm;
    Rng rng(1);
    JointModel model(small_joint_config(), rng);
    Trainer trainer(model, sliding_squares(rng), options);
    const std::map<std::string, Tensor> before = model.parameters().values();
    const Tensor slvs = trainer.sequence_slvs();
    const EpochStats stats = trainer.run_epoch();
    double squared =
        (trainer.sequence_slvs().data - slvs.data).matrix().cast<double>().squaredNorm();
    for (Parameter* p : model.parameters().all())
      squared +=
          (p->value().data - before.at(p->name()).data).matrix().cast<double>().squaredNorm();
    *moved = std::sqrt(squared);
    return stats;
  };
  double free_move = 0, clipped_move = 0;
  const EpochStats free = one_step(0, &free_move);
  EXPECT_GT(free.gradient_norm_max, 0.0);
  EXPECT_EQ(free.gradient_norm_median, free.gradient_norm_max);  // one step
  EXPECT_NEAR(free_move, lr * free.gradient_norm_max, 0.01 * free_move);
  const EpochStats clipped = one_step(free.gradient_norm_max / 2, &clipped_move);
  EXPECT_EQ(clipped.gradient_norm_max, free.gradient_norm_max);  // measured before the clip
  EXPECT_NEAR(clipped_move, free_move / 2, 0.01 * free_move);
}

TEST(SharedSlvRows, NumberTheKeysInTheOrderTheyFirstAppear) {
  EXPECT_EQ(shared_slv_rows({"b", "a", "b", "c", "a"}), (std::vector<size_t>{0, 1, 0, 2, 1}));
  EXPECT_TRUE(shared_slv_rows({}).empty());
}

TEST(Trainer, SequencesGivenOneSlvRowLearnOneSlv) {
  TrainOptions options;
  options.batch_size = 2;
  Rng rng(1);
  JointModel model(small_joint_config(), rng);
  Trainer trainer(model, sliding_squares(rng), options, {0, 1, 0});
  for (int e = 0; e < 3; ++e) trainer.run_epoch();
  const Tensor slvs = trainer.sequence_slvs();
  ASSERT_EQ(slvs.shape, (Shape{3, small_joint_config().slv.dim}));
  const auto row = [&](Index i) { return slvs.matrix(3, slvs.shape[1]).row(i); };
  EXPECT_GT(row(0).cwiseAbs().maxCoeff(), 0.0f);
  EXPECT_TRUE((row(0).array() == row(2).array()).all());
  EXPECT_FALSE((row(0).array() == row(1).array()).all());
}

TEST(Trainer, RefusesSlvRowsOfAnotherCountOrWithAGap) {
  Rng rng(1);
  JointModel model(small_joint_config(), rng);
  for (const std::vector<size_t>& rows :
       {std::vector<size_t>{0, 1}, std::vector<size_t>{0, 2, 0}}) {
    EXPECT_THROW(Trainer(model, sliding_squares(rng), TrainOptions{}, rows), std::invalid_argument);
  }
}

// Every sequence in exactly one batch; without jitter the batches are runs of the sorted lengths,
// and with jitter the members of a batch still lie within 2 x jitter plus the gap of the next
// lengths.
TEST(LengthGroupedBatches, CoverEverySequenceOnceAndGroupSimilarLengths) {
  const std::vector<Index> lengths{90, 10, 50, 11, 91, 52, 12, 92, 51, 13};
  Rng rng(3);
  const auto exact = length_grouped_batches(lengths, 3, 0, rng);
  ASSERT_EQ(exact.size(), 4u);
  std::set<std::vector<Index>> got;
  for (const auto& batch : exact) {
    std::vector<Index> l;
    for (size_t i : batch) l.push_back(lengths[i]);
    std::sort(l.begin(), l.end());
    got.insert(l);
  }
  EXPECT_EQ(got, (std::set<std::vector<Index>>{{10, 11, 12}, {13, 50, 51}, {52, 90, 91}, {92}}));

  std::set<std::vector<size_t>> compositions;
  for (int epoch = 0; epoch < 20; ++epoch) {
    std::vector<int> seen(lengths.size(), 0);
    for (auto batch : length_grouped_batches(lengths, 3, 2.0, rng)) {
      Index lo = 1000, hi = 0;
      for (size_t i : batch) {
        ++seen[i];
        lo = std::min(lo, lengths[i]);
        hi = std::max(hi, lengths[i]);
      }
      EXPECT_LE(hi - lo, 45);  // never a short and a long one together
      std::sort(batch.begin(), batch.end());
      compositions.insert(batch);
    }
    EXPECT_EQ(seen, std::vector<int>(lengths.size(), 1));
  }
  EXPECT_GT(compositions.size(), 4u);  // the jitter varies who shares a batch
  EXPECT_THROW(length_grouped_batches(lengths, 0, 2.0, rng), std::invalid_argument);
  EXPECT_THROW(length_grouped_batches(lengths, 3, -1.0, rng), std::invalid_argument);
  EXPECT_THROW(length_grouped_batches(lengths, 3, std::nan(""), rng), std::invalid_argument);
}

TEST(ConsecutiveBatches, CutTheOrderInRunsOfTheBatchSizeWithTheRestLast) {
  const std::vector<size_t> order{4, 0, 3, 1, 2};
  EXPECT_EQ(consecutive_batches(order, 2), (std::vector<std::vector<size_t>>{{4, 0}, {3, 1}, {2}}));
  EXPECT_EQ(consecutive_batches(order, 5), (std::vector<std::vector<size_t>>{{4, 0, 3, 1, 2}}));
  EXPECT_TRUE(consecutive_batches({}, 3).empty());
  EXPECT_THROW(consecutive_batches(order, 0), std::invalid_argument);
}

}  // namespace
}  // namespace slv
