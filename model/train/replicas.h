// Copies of the model for running the sequences of one batch at once, one sequence per thread.
// A tape's backward adds into its parameters' gradients, so two sequences cannot share a model
// across threads; each part of a batch runs on its own copy instead. Copy 0 is the model itself.
// Before a step the others take its values; after it their gradients are added into its own,
// always in the order of the copies, so a training run does not depend on the thread count (as
// long as every batch has two sequences or more: a batch of one keeps the ops' own threads).
#pragma once

#include <functional>
#include <memory>
#include <vector>

#include "slv/joint_model.h"

namespace slv {

// Freezes the RWKV of `store` and lists what the joint training updates: the model's other
// weights, then the SLV table.
std::vector<Parameter*> joint_training_parameters(ParameterStore& store, Parameter* slvs);

struct LossValues {
  double total = 0, joint = 0, image = 0, point = 0, language = 0;
};

class ModelReplicas {
 public:
  // `count` copies in all, the first being `model` with `slvs` (both outlive this). Each other
  // copy holds all of the model, the frozen RWKV too, and takes all of its values every step:
  // about a millisecond with the default RWKV of 4 x 128, but a large one (RWKV-4-169M's 0.66
  // GB) would cost that much memory and copying per copy and step.
  ModelReplicas(JointModel& model, Parameter& slvs, size_t count);

  // Forward and backward of a batch given as parts, each one sequence (a batch of one), no more
  // parts than copies: part i on copy i with SLV row slv_rows[i], over up to num_threads()
  // threads; inside, each op runs on one thread. The other copies first take copy 0's values,
  // and afterwards their gradients are added into copy 0's and cleared. Each part's loss is
  // weighted by its share of the target frames (joint, image, points) and of the instruction
  // tokens (language), so copy 0 ends with the gradient of the batch taken whole, and the
  // returned terms are the whole's. An exception in a part is rethrown here once all parts have
  // ended, the other copies' gradients cleared and copy 0's left partial.
  LossValues backward(const std::vector<SequenceBatch>& parts, const std::vector<int>& slv_rows);

 private:
  struct Copy {
    JointModel* model;
    Parameter* slvs;
  };

  void run(size_t parts, const std::function<void(size_t)>& body);
  void pull(size_t parts);
  void reduce(size_t parts);

  std::vector<Copy> copies_;
  std::vector<std::vector<Parameter*>> trained_;  // per copy, in one order
  std::vector<std::vector<Parameter*>> all_;      // per copy: every parameter, frozen too
  std::vector<std::unique_ptr<JointModel>> owned_models_;
  std::vector<std::unique_ptr<Parameter>> owned_slvs_;
};

}  // namespace slv
