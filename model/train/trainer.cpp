#include "train/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <stdexcept>

#include "optim/gradient_clip.h"
#include "train/replicas.h"
#include "train/training_state.h"

namespace slv {
namespace {

void add_noise(Tensor& t, float stddev, Rng& rng) {
  if (stddev <= 0) return;
  std::normal_distribution<float> noise(0.0f, stddev);
  for (Index i = 0; i < t.numel(); ++i) t.data[i] += noise(rng);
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
  if (options.batch_size < 1) throw std::invalid_argument("batch size must be at least 1");
  replicas_ = std::make_unique<ModelReplicas>(
      model_, slvs_, std::min<size_t>(size_t(options.batch_size), data_.size()));
  optimiser_.set_lr_scale(trained_.size() - 1, options.slv_learning_rate_scale);
  for (const TrainingSequence& s : data_) {
    if (s.instructions.empty())
      throw std::invalid_argument("a training sequence has no instruction");
    if (s.images.rank() != 4 || s.images.shape[0] < 2)
      throw std::invalid_argument("a sequence needs >= 2 frames");
  }
}

SequenceBatch Trainer::make_part(size_t member) {
  const TrainingSequence& s = data_[member];
  const auto one = [](const Tensor& t) {
    Shape shape{1};
    shape.insert(shape.end(), t.shape.begin(), t.shape.end());
    return Tensor(shape, t.data);
  };
  SequenceBatch part{
      one(s.images), one(s.masks_b), one(s.masks_c), one(s.joints), Tensor(), Tensor(), {}, {}};
  part.lengths.push_back(s.images.shape[0]);
  std::uniform_int_distribution<size_t> pick(0, s.instructions.size() - 1);
  part.instructions.push_back(s.instructions[pick(rng_)]);
  part.input_images = part.images;
  part.input_joints = part.joints;
  add_noise(part.input_images, options_.image_noise, rng_);
  add_noise(part.input_joints, options_.joint_noise, rng_);
  part.joint_feedback = options_.joint_feedback;
  part.joint_feedback_reset = options_.joint_feedback_reset;
  return part;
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
  std::vector<double> norms;
  std::vector<Index> lengths;
  for (const TrainingSequence& s : data_) lengths.push_back(s.images.shape[0]);
  for (const std::vector<size_t>& members :
       length_grouped_batches(lengths, options_.batch_size, options_.length_jitter, rng_)) {
    // Each sequence is a part of its own, on its own copy of the model.
    std::vector<SequenceBatch> parts;
    std::vector<int> rows;
    for (size_t m : members) {
      parts.push_back(make_part(m));
      rows.push_back(int(slv_rows_[m]));
    }
    const LossValues l = replicas_->backward(parts, rows);
    norms.push_back(clip_gradient_norm(trained_, options_.max_gradient_norm));
    optimiser_.step();
    optimiser_.zero_grad();
    stats.total += l.total;
    stats.joint += l.joint;
    stats.image += l.image;
    stats.point += l.point;
    stats.language += l.language;
    ++stats.batches;
  }
  for (double* v : {&stats.total, &stats.joint, &stats.image, &stats.point, &stats.language})
    *v /= stats.batches;
  if (!norms.empty()) {
    stats.gradient_norm_max = *std::max_element(norms.begin(), norms.end());
    std::nth_element(norms.begin(), norms.begin() + norms.size() / 2, norms.end());
    stats.gradient_norm_median = norms[norms.size() / 2];
  }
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
