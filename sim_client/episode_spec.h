// Episode specs: a JSON file lists the episodes to run, each with its task,
// cubes, layout, instruction, seed and step limit. The same format drives the
// expert demonstrations, the evaluation of Table II and any user's own runs.
//
//   {"episodes": [{
//      "id": "lift-red-0",                       optional, default "episode-<n>"
//      "task": "stack", "cube": "red", "base": "green",   base only for stack
//      "layout": {"red": [0.45, -0.15, 0.0], "green": [0.57, 0.0, 0.0],
//                 "blue": [0.45, 0.15, 0.0]},    x, y (m) and yaw (rad) per cube
//      "instruction": "Stack the red cube to the green",  optional, default the
//                                                canonical instruction of the task
//      "seed": 7,                                optional, default 0
//      "step_limit": 200                         optional, default kDefaultStepLimit
//   }]}
//
// Parsing is strict: unknown keys, wrong types, numbers out of range, cubes
// off the table or overlapping are errors that name the offending field.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "layout.h"
#include "tasks.h"

namespace slv::sim {

constexpr int kDefaultStepLimit = 300;  // 30 s at 10 Hz; the paper's Stack averages 133 steps
constexpr int kMaxStepLimit = 3000;
constexpr size_t kMaxInstructionBytes = 500;

struct EpisodeSpec {
  std::string id;
  TaskGoal goal;
  Layout layout{};
  std::string instruction;
  uint64_t seed = 0;
  int step_limit = kDefaultStepLimit;
};

struct SpecError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Throws SpecError naming the field (for example "episodes[2].layout.red[0]").
std::vector<EpisodeSpec> parse_episode_specs(const std::string& json_text);
std::vector<EpisodeSpec> load_episode_specs(const std::string& path);

std::string episode_specs_json(const std::vector<EpisodeSpec>& specs);

// One episode, in the form of an entry of the list; results and dataset
// manifests record the episode they came from in this form. `where` prefixes
// the field names in errors; `index` makes the default id.
nlohmann::json episode_spec_json(const EpisodeSpec& spec);
EpisodeSpec parse_episode_spec(const nlohmann::json& entry, const std::string& where,
                               size_t index = 0);

}  // namespace slv::sim
