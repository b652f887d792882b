// Recording the demonstration dataset (the paper's section IV-A): the scripted
// expert performs 10 Lift, 10 Roll and 20 Stack demonstrations at the training
// positions, and the joints and 64x64 front images of every 10 Hz step are
// written in the format of model/train/demonstrations.h with the episode each
// sequence came from.
//
// The k-th demonstration at the training positions uses
// demonstration_arrangements()[23k mod 40], so that within each task the named
// cube stands on every one of the six slots; the named colours cycle through
// red, green, blue (Lift, Roll) and through the six ordered pairs (Stack).
// Beyond the paper, `test_share` moves the last part of each task's
// demonstrations to random places of the test range (case 2's), so that the
// motion is shown depths, sides and yaws between the slots.
//
// `target_noise` shows the way back to the plan from beside it.
//
// Each demonstration runs the expert's whole plan and then holds its last targets for `rest_steps`,
// so a learned policy also sees how a finished task looks; it must pass the task's check at the
// end. A failed attempt is retried with a fresh variation (seed).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "episode_spec.h"

namespace slv::sim {

struct CollectOptions {
  int lift = 10, roll = 10, stack = 20;
  // The share of each task's demonstrations, rounded, at random_test_layout() places (the
  // task's last ones); 0 is the paper's dataset, all at the training positions.
  double test_share = 0;
  // The settled standard deviation (rad) of the correlated noise added to the expert's arm
  // targets (target_noise.h); 0 records the plan as it is.
  double target_noise = 0;
  uint64_t seed = 0;     // draws every demonstration's variation and the test-range places
  int rest_steps = 5;    // after the plan's end
  int max_attempts = 5;  // per demonstration
  int image_size = 64;
};

// The episodes to record, in order (Lift, Roll, Stack); step limits are set
// when each is recorded, from the expert's plan. Throws std::invalid_argument
// for a test_share outside [0, 1] or a negative target_noise.
std::vector<EpisodeSpec> demonstration_specs(const CollectOptions& options);

struct TaskSummary {
  Task task;
  int sequences = 0, retries = 0;
  int min_steps = 0, max_steps = 0;
  double mean_steps = 0;
};

struct CollectReport {
  std::string content_sha256;
  std::vector<TaskSummary> tasks;
  int frames = 0;
  double seconds = 0;
};

// Records every demonstration and writes the set to `dir`. `progress` is told
// each finished sequence. Throws std::runtime_error if one fails every attempt.
CollectReport collect_demonstrations(const std::string& scene_path, const std::string& dir,
                                     const CollectOptions& options,
                                     const std::function<void(const std::string&)>& progress = {});

// The episodes the dataset in `dir` recorded (its manifest), each with its sequence's id (the
// file's stem, "seq_000", as the bundle's training_slvs.json names them) and `step_limit`: the
// training layouts, for replaying them with a model. Throws std::runtime_error for a manifest
// that cannot be read.
std::vector<EpisodeSpec> recorded_episodes(const std::string& dir, int step_limit);

}  // namespace slv::sim
