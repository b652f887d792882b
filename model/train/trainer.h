// Joint training (§4.5): SATrRNN, the SLV connectors and one SLV per training
// sequence (or one shared by the sequences of an instruction) learn together with RAdam while the
// RWKV stays frozen. Every step draws a paraphrase of each sequence's instruction and adds Gaussian
// noise to the input images and joints (targets stay clean); full BPTT over each sequence. The
// sequences of a batch run at once, each on its own copy of the model (train/replicas.h), and
// their gradients are summed as the batch's would be.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "optim/radam.h"
#include "slv/joint_model.h"
#include "train/length_batches.h"
#include "train/replicas.h"

namespace slv {

// The SLV table's row of each sequence when the sequences with equal keys share one: one row per
// distinct key, numbered in the order the keys first appear (keys "a", "b", "a" give 0, 1, 0).
std::vector<size_t> shared_slv_rows(const std::vector<std::string>& keys);

// One demonstration, normalised: images and masked images [T, 3, S, S], joints [T, joints].
struct TrainingSequence {
  Tensor images, masks_b, masks_c;
  Tensor joints;
  std::vector<std::vector<int>> instructions;  // tokenised paraphrases of its task, at least one
};

struct TrainOptions {
  int batch_size = 8;
  double learning_rate = 1e-3;
  // The SLVs' learning rate as a multiple of learning_rate. The paper uses one
  // rate for all; a larger one spreads the SLVs further apart in the same
  // number of epochs (each SLV sees one gradient per epoch, a weight one per batch).
  double slv_learning_rate_scale = 1.0;
  // A step schedule with one milestone (PyTorch's MultiStepLR): epochs after lr_milestone train at
  // learning_rate * lr_gamma, the SLVs' scale kept. 0 keeps one rate. With a constant rate the
  // joint loss stalls at the noise of small batches; ten epochs at a tenth of it halved the loss.
  int lr_milestone = 0;
  double lr_gamma = 0.1;
  float image_noise = 0.02f;  // std of the noise on input images (EIPL's value)
  float joint_noise = 0.02f;  // std of the noise on normalised input joints
  float joint_feedback = 0;   // SequenceBatch::joint_feedback of every batch (0: teacher forcing)
  int joint_feedback_reset = 0;  // SequenceBatch::joint_feedback_reset of every batch (0: never)
  // Batches group sequences of about the same length (frames): ordered by length plus uniform
  // noise of up to this many frames either way. 0 makes the same batches every epoch; a value
  // far above the spread of lengths makes random batches.
  double length_jitter = 10;
  // Each step's gradient (all trained weights and the SLVs, as one vector) is scaled down to this
  // norm when longer (optim/gradient_clip.h); 0 leaves it alone, as the paper.
  double max_gradient_norm = 0;
  uint64_t seed = 0;
};

struct EpochStats {
  int epoch = 0;  // 1-based number of the epoch just run
  double total = 0, joint = 0, image = 0, point = 0,
         language = 0;  // means over the epoch's batches
  // The steps' gradient norms before any clipping (the median of an even count is the upper of
  // the middle two): where a loss spike's step stands out.
  double gradient_norm_median = 0, gradient_norm_max = 0;
  int batches = 0;
  double seconds = 0;
};

class Trainer {
 public:
  // Freezes the RWKV; everything else in the model trains. `slv_rows` gives each sequence its row
  // of the SLV table (rows 0..R-1, each used): empty gives every sequence its own, as the paper.
  // Throws std::invalid_argument for a list of another length or with an unused row.
  Trainer(JointModel& model, std::vector<TrainingSequence> data, TrainOptions options,
          std::vector<size_t> slv_rows = {});

  EpochStats run_epoch();
  int epochs_done() const { return epoch_; }
  // The base learning rate of 1-based epoch `epoch` (the schedule of TrainOptions).
  double learning_rate(int epoch) const;
  // The learned SLV of each training sequence [N, dim] (sequences that share a row, the same).
  Tensor sequence_slvs() const;

  // Everything needed to continue bit for bit: weights, SLVs, optimiser
  // state, epoch and random state (a safetensors file).
  void save_checkpoint(const std::string& path) const;
  void load_checkpoint(const std::string& path);

 private:
  // Sequence `member` as a batch of one, with its paraphrase drawn and its inputs' noise added.
  SequenceBatch make_part(size_t member);

  JointModel& model_;
  std::vector<TrainingSequence> data_;
  TrainOptions options_;
  std::vector<size_t> slv_rows_;  // per sequence
  Parameter slvs_;
  std::vector<Parameter*> trained_;  // the model's trainable weights, then the SLVs
  RAdam optimiser_;
  std::unique_ptr<ModelReplicas> replicas_;  // a copy of the model per sequence of a batch
  Rng rng_;
  int epoch_ = 0;
};

}  // namespace slv
