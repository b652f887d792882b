// What slv-train's `lm` and `joint` share: the files of a run's folder, the --threads and --seed
// settings, and the epoch loop (resume from a checkpoint, run the remaining epochs with progress
// and log, checkpoint on a schedule).
#pragma once

#include <algorithm>
#include <cstdint>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "tools/progress.h"

namespace slv::tools {

// The files of a run's output folder.
inline constexpr char kCheckpoint[] = "checkpoint.safetensors";
inline constexpr char kLog[] = "log.jsonl";
inline constexpr char kRwkvFile[] = "rwkv.safetensors";  // what `lm` trains

// --threads and --seed, which every training command takes.
struct Common {
  int threads = std::max(1u, std::thread::hardware_concurrency());
  uint64_t seed = 0;
};

struct Schedule {
  std::string out;  // output folder, created if needed
  int epochs = 0;   // in all, a resumed run's earlier ones included
  int checkpoint_every = 1;
  bool resume = false;
};

// What a model's trainer does for the loop.
struct EpochHooks {
  std::function<int(const std::string&)> load;   // loads a checkpoint, returns its epochs done
  std::function<Terms()> run;                    // runs one epoch, returns its loss terms
  std::function<void(const std::string&)> save;  // writes a checkpoint
};

struct Outcome {
  std::vector<double> epoch_seconds;  // each epoch's wall time, a resumed run's earlier ones too
  Terms last;                         // of the last epoch (in the log, when this call ran none)
};

// What a card says of the epochs' wall times. The median and the longest show an epoch that
// includes time the run did not train (the process stopped, another job on the cores).
struct EpochTimes {
  double total = 0, median = 0, longest = 0;  // median: the upper middle one of an even count
};
EpochTimes epoch_times(std::vector<double> seconds);

// The checkpoint side of the hooks, alike for Trainer and LmTrainer.
template <typename T>
EpochHooks checkpoint_hooks(T& trainer) {
  EpochHooks hooks;
  hooks.load = [&trainer](const std::string& path) {
    trainer.load_checkpoint(path);
    return trainer.epochs_done();
  };
  hooks.save = [&trainer](const std::string& path) { trainer.save_checkpoint(path); };
  return hooks;
}

// Runs the epochs the checkpoint has not seen (all of them without resume), drawing and logging
// each, and checkpoints every `checkpoint_every` epochs and after the last.
Outcome train_epochs(const Schedule& schedule, const EpochHooks& hooks);

}  // namespace slv::tools
