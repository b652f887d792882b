// The demonstration dataset: what the simulator records (`slv-sim collect`) and data preparation
// reads. Raw, as recorded: joints in their own units and 8-bit camera images; the training tensors
// (normalised, with masks) are made from it by data preparation (train/dataset.h).
//
// A folder with manifest.json
//
//   {"format": "slv-demonstrations", "version": 1,
//    "control_hz": 10, "camera": "front", "image_size": 64,
//    "joints": {"names": ["joint1", ..., "gripper"], "lower": [...], "upper": [...]},
//    "source": {...},               free-form: how it was recorded (scene hash, seed, counts)
//    "content_sha256": "...",       SHA-256 of the compact JSON text of "sequences"
//    "sequences": [{"file": "seq_000.safetensors", "sha256": "...", "steps": 52,
//                   "instruction": "Lift the red cube", "episode": {...}}, ...]}
//
// "lower" and "upper" are the joints' ranges, which normalisation maps to [0.1, 0.9]. "episode" is
// the episode the sequence was recorded from, in the simulator's episode-spec form (task, cubes,
// layout, seed). Each sequence file holds
//
//   joints  F32 [steps + 1, joints]   measured at each control step, before acting, and after the
//   last images  U8  [steps + 1, S, S, 3]  RGB, row 0 at the top, taken with the joints
//
// Every file's SHA-256 is in the manifest, and the content hash covers those and the rest of each
// sequence's entry, so one hash names the whole dataset.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "autodiff/tensor.h"

namespace slv {

struct Demonstration {
  std::string instruction;
  nlohmann::json episode = nlohmann::json::object();
  Tensor joints;  // [T, joints]
  Tensor images;  // [T, S, S, 3], values 0..255
  // Filled in by the writer and the reader.
  std::string file, sha256;
  int steps = 0;  // control steps; the tensors hold steps + 1 frames
};

struct DemonstrationSet {
  int control_hz = 10;
  std::string camera = "front";
  int image_size = 64;
  std::vector<std::string> joint_names;
  std::vector<double> joint_lower, joint_upper;
  nlohmann::json source = nlohmann::json::object();
  std::vector<Demonstration> sequences;
  std::string content_sha256;  // filled in by the writer and the reader
};

// Creates `dir` if needed, writes one file per sequence and then the manifest (last, so that a
// write cut short leaves a folder that does not read). Fills in each sequence's file and sha256
// and the set's content_sha256, and returns the latter. Throws std::runtime_error on anything the
// reader would reject.
std::string write_demonstrations(const std::string& dir, DemonstrationSet& set);

// The manifest alone, checked field by field (sequence tensors left empty). Throws
// std::runtime_error naming the field: wrong format or version, missing or mistyped fields,
// joint ranges that do not match the names, a content hash that does not match.
DemonstrationSet parse_demonstration_manifest(const std::string& json_text);

// The manifest and every sequence, each file checked against its hash and its tensors against the
// manifest (shapes, steps + 1 frames, pixel values, finite joints).
DemonstrationSet read_demonstrations(const std::string& dir);

}  // namespace slv
