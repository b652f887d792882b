// Prepared training data on disk: what data collection hands to joint training.
//
// A folder with manifest.json
//
//   {"format": "slv-dataset", "version": 1, "image_size": 64, "joints": 8,
//    "sequences": [{"file": "seq_000.safetensors", "instructions": ["Lift the red cube", ...],
//                   "task": "lift", "sha256": "..." (optional)}, ...]}
//
// and one safetensors file per sequence holding `images`, `masks_b`, `masks_c` [T, 3, S, S] (F16:
// the values are already normalised to [0.1, 0.9], where F16 keeps 3 decimal digits) and `joints`
// [T, joints] (F32, normalised: the targets of the main loss keep full precision).
#pragma once

#include <string>
#include <vector>

#include "text/tokenizer.h"
#include "train/trainer.h"

namespace slv {

struct DatasetSequence {
  Tensor images, masks_b, masks_c;        // [T, 3, S, S]
  Tensor joints;                          // [T, joints]
  std::vector<std::string> instructions;  // paraphrases of the task, at least one
  std::string task;                       // free text ("lift", "stack red on blue", ...)
};

// Creates `dir` if needed and writes the manifest (with each file's SHA-256) and one file per
// sequence; image_size and joints are read off the first sequence. Throws std::runtime_error on
// anything read_dataset would reject.
void write_dataset(const std::string& dir, const std::vector<DatasetSequence>& sequences);

// Throws std::runtime_error naming the file and the problem: missing or malformed manifest, wrong
// format or version, a missing tensor, shapes inconsistent with image_size and joints, fewer than
// 2 frames, no instruction, a checksum that does not match.
std::vector<DatasetSequence> read_dataset(const std::string& dir);

// Each instruction encoded with `tokenizer`.
std::vector<TrainingSequence> tokenize(const std::vector<DatasetSequence>& sequences,
                                       const Tokenizer& tokenizer);

}  // namespace slv
