// Pretraining the RWKV alone on tokenised sentences (the instruction corpus
// and any text the user adds), before it is frozen for joint training. Each
// sentence is framed BOS + sentence -> sentence + EOS (rwkv/sentences.h).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "optim/radam.h"
#include "rwkv/rwkv.h"

namespace slv {

struct LmOptions {
  int batch_size = 16;
  double learning_rate = 1e-3;
  // When set, batches hold sentences of about the same length in tokens (length_grouped_batches
  // with this jitter); unset, random batches. A batch is padded to its longest sentence: on
  // WordNet's lines (1 to 82 words) random batches of 16 are about 2.3 times their real length.
  std::optional<double> length_jitter;
  uint64_t seed = 0;
};

class LmTrainer {
 public:
  // Trains every parameter of `rwkv` (those under its prefix in `store`).
  LmTrainer(ParameterStore& store, const Rwkv& rwkv, std::vector<std::vector<int>> sentences,
            LmOptions options);
  // One pass over the shuffled sentences; returns the mean token cross-entropy.
  double run_epoch();
  int epochs_done() const { return epoch_; }

  // Everything needed to continue bit for bit: weights, optimiser state, epoch
  // and random state, in a safetensors file laid out like Trainer's checkpoints.
  void save_checkpoint(const std::string& path) const;
  void load_checkpoint(const std::string& path);

 private:
  const Rwkv& rwkv_;
  std::vector<std::vector<int>> sentences_;
  LmOptions options_;
  RAdam optimiser_;
  Rng rng_;
  int epoch_ = 0;
};

// exp(mean cross-entropy per predicted token, EOS included) of `sentences`.
double perplexity(const Rwkv& rwkv, const std::vector<std::vector<int>>& sentences,
                  int batch_size = 32);

}  // namespace slv
