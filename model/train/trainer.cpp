#include "train/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>

#include "train/training_state.h"

namespace slv {
namespace {

// Freezes the RWKV and lists what trains: the model's other weights, then the SLVs.
std::vector<Parameter*> joint_training_parameters(ParameterStore& store, Parameter* slvs) {
  store.set_frozen("rwkv.", true);
  std::vector<Parameter*> out;
  for (Parameter* p : store.all()) {
    if (!p->frozen()) out.push_back(p);
  }
  out.push_back(slvs);
  return out;
}

void add_noise(Tensor& t, float stddev, Rng& rng) {
  if (stddev <= 0) return;
  std::normal_distribution<float> noise(0.0f, stddev);
  for (Index i = 0; i < t.numel(); ++i) t.data[i] += noise(rng);
}

// Copies sequence `from` [T, rest...] into row `row` of a [B, T_max, rest...] tensor.
void place(const Tensor& from, Tensor& into, Index row) {
  const Index per_row = into.numel() / into.shape[0];
  into.data.segment(row * per_row, from.numel()) = from.data;
}

// Each sequence's own row when none are given; otherwise checked to number the rows densely.
std::vector<size_t> checked_slv_rows(std::vector<size_t> rows, size_t sequences) {
  if (rows.empty()) {
    for (size_t i = 0; i < sequences; ++i) rows.push_back(i);
    return rows;
  }
  if (rows.size() != sequences) {
    throw std::invalid_argument(std::to_string(rows.size()) + " SLV rows given for " +
                                std::to_string(sequences) + " sequences");
  }
  const size_t count = *std::max_element(rows.begin(), rows.end()) + 1;
  std::vector<bool> used(count, false);
  for (size_t r : rows) used[r] = true;
  if (std::find(used.begin(), used.end(), false) != used.end())
    throw std::invalid_argument("an SLV row below the largest is not used by any sequence");
  return rows;
}

Index row_count(const std::vector<size_t>& rows) {
  return rows.empty() ? 0 : Index(*std::max_element(rows.begin(), rows.end()) + 1);
}

}  // namespace

std::vector<size_t> shared_slv_rows(const std::vector<std::string>& keys) {
  std::map<std::string, size_t> row_of;
  std::vector<size_t> rows;
  for (const std::string& key : keys)
    rows.push_back(row_of.try_emplace(key, row_of.size()).first->second);
  return rows;
}

Trainer::Trainer(JointModel& model, std::vector<TrainingSequence> data, TrainOptions options,
                 std::vector<size_t> slv_rows)
    : model_(model),
      data_(std::move(data)),
      options_(options),
      slv_rows_(checked_slv_rows(std::move(slv_rows), data_.size())),
      slvs_("slv.table", Tensor({row_count(slv_rows_), model.config().slv.dim})),
      trained_(joint_training_parameters(model.parameters(), &slvs_)),
      optimiser_(trained_, RAdamOptions{options.learning_rate}),
      rng_(options.seed) {
  if (data_.empty()) throw std::invalid_argument("no training sequences");
  optimiser_.set_lr_scale(trained_.size() - 1, options.slv_learning_rate_scale);
  if (options.batch_size < 1) throw std::invalid_argument("batch size must be at least 1");
  for (const TrainingSequence& s : data_) {
    if (s.instructions.empty())
      throw std::invalid_argument("a training sequence has no instruction");
    if (s.images.rank() != 4 || s.images.shape[0] < 2)
      throw std::invalid_argument("a sequence needs >= 2 frames");
  }
}

SequenceBatch Trainer::make_batch(const std::vector<size_t>& members, Var* slv_rows) {
  const Index b = static_cast<Index>(members.size());
  Index steps = 0;
  for (size_t m : members) steps = std::max(steps, data_[m].images.shape[0]);
  const Shape& frame = data_[members[0]].images.shape;
  const Shape images{b, steps, frame[1], frame[2], frame[3]};
  SequenceBatch batch{Tensor(images),
                      Tensor(images),
                      Tensor(images),
                      Tensor({b, steps, data_[members[0]].joints.shape[1]}),
                      Tensor(),
                      Tensor(),
                      {},
                      {}};
  std::vector<int> rows;
  for (Index i = 0; i < b; ++i) {
    const TrainingSequence& s = data_[members[i]];
    place(s.images, batch.images, i);
    place(s.masks_b, batch.masks_b, i);
    place(s.masks_c, batch.masks_c, i);
    place(s.joints, batch.joints, i);
    batch.lengths.push_back(s.images.shape[0]);
    std::uniform_int_distribution<size_t> pick(0, s.instructions.size() - 1);
    batch.instructions.push_back(s.instructions[pick(rng_)]);
    rows.push_back(static_cast<int>(slv_rows_[members[i]]));
  }
  batch.input_images = batch.images;
  batch.input_joints = batch.joints;
  add_noise(batch.input_images, options_.image_noise, rng_);
  add_noise(batch.input_joints, options_.joint_noise, rng_);
  batch.joint_feedback = options_.joint_feedback;
  batch.joint_feedback_reset = options_.joint_feedback_reset;
  *slv_rows = ops::embedding(slvs_.var(), rows);
  return batch;
}

Tensor Trainer::sequence_slvs() const {
  const Index dim = slvs_.value().shape[1];
  Tensor out({Index(data_.size()), dim});
  for (size_t i = 0; i < data_.size(); ++i)
    out.data.segment(Index(i) * dim, dim) =
        slvs_.value().data.segment(Index(slv_rows_[i]) * dim, dim);
  return out;
}

double Trainer::learning_rate(int epoch) const {
  const bool after = options_.lr_milestone > 0 && epoch > options_.lr_milestone;
  return options_.learning_rate * (after ? options_.lr_gamma : 1.0);
}

EpochStats Trainer::run_epoch() {
  const auto start = std::chrono::steady_clock::now();
  optimiser_.set_lr(learning_rate(epoch_ + 1));  // from the epoch, so a resumed run agrees
  EpochStats stats;
  std::vector<Index> lengths;
  for (const TrainingSequence& s : data_) lengths.push_back(s.images.shape[0]);
  for (const std::vector<size_t>& members :
       length_grouped_batches(lengths, options_.batch_size, options_.length_jitter, rng_)) {
    Tape tape;
    Losses l;
    {
      Recording on(tape);
      Var slv_rows;
      const SequenceBatch batch = make_batch(members, &slv_rows);
      l = model_.losses(batch, slv_rows);
    }
    tape.backward(l.total);
    optimiser_.step();
    optimiser_.zero_grad();
    stats.total += l.total.value().data[0];
    stats.joint += l.joint.value().data[0];
    stats.image += l.image.value().data[0];
    stats.point += l.point.value().data[0];
    stats.language += l.language.value().data[0];
    ++stats.batches;
  }
  for (double* v : {&stats.total, &stats.joint, &stats.image, &stats.point, &stats.language})
    *v /= stats.batches;
  stats.epoch = ++epoch_;
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return stats;
}

void Trainer::save_checkpoint(const std::string& path) const {
  save_training_state(path, optimiser_, rng_, epoch_);
}

void Trainer::load_checkpoint(const std::string& path) {
  epoch_ = load_training_state(path, optimiser_, rng_);
}

}  // namespace slv
