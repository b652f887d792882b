// slv-train's `joint`: train SATrRNN, the SLV connectors and the SLVs with the frozen RWKV on a
// prepared dataset, then write the model bundle with its card (card.md) and the SLV each
// demonstration was given (training_slvs.json).
#pragma once

#include <string>
#include <vector>

#include "slv/error_regression.h"
#include "slv/joint_model.h"
#include "tools/epochs.h"
#include "train/trainer.h"

namespace slv::tools {

struct JointArgs {
  std::string data;
  std::string tokenizer = "tokenizer.json";
  std::string rwkv = std::string("lm/") + kRwkvFile;
  TrainOptions options;  // the seed is --seed
  LossWeights weights;   // alpha, beta, gamma of the training loss (the paper's by default)
  // Only for a dataset prepared elsewhere: `prepare` records its own bounds
  // (dataset_normalisation).
  std::vector<float> joint_min, joint_max;
  std::string dtype = "f32";
  ErOptions er;  // the bundle's defaults for serving
  // Where the served regression starts: "zero" (the paper) or "tasks" (zero and each task's mean
  // training SLV, ErOptions::starts).
  std::string er_starts = "zero";
  // "sequence": an SLV per training sequence (the paper); "instruction": the sequences of one
  // instruction (DatasetSequence::task, the same task and cubes) share one.
  std::string slv_per = "sequence";
  double noise_words = 0;  // the share of pseudo-word copies among each sequence's sentences
  Schedule schedule{"joint", 100, 10, false};
};

// Trains (resuming with --resume), then writes OUT/bundle/.
void run_joint(const JointArgs& args, const Common& common);

}  // namespace slv::tools
