// The model bundle (DESIGN §4.9): a trained model in one folder.
//
//   model.safetensors  every weight of the JointModel under its store name ("satrrnn.*", "rwkv.*",
//                      "slv.*"), all F32 or all F16
//   config.json        {"format": "slv-bundle", "version": 1, ...}: the whole JointConfig, the
//                      normalisation bounds, ER defaults, mask-predictor settings, the tokenizer's
//                      special ids and the weights file's dtype and SHA-256
//   tokenizer.json     the Tokenizer (Hugging Face format)
//   card.md            how the model was trained: Markdown written by the caller, kept verbatim
//
// Loading checks every part against config.json and fails with a BundleError that names the file
// and what is wrong; saving refuses anything that loading would reject.
#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "io/safetensors.h"
#include "slv/error_regression.h"
#include "slv/joint_model.h"
#include "text/tokenizer.h"

namespace slv {

// The files of a bundle folder.
inline constexpr char kConfigFile[] = "config.json";
inline constexpr char kWeightsFile[] = "model.safetensors";
inline constexpr char kTokenizerFile[] = "tokenizer.json";
inline constexpr char kCardFile[] = "card.md";

class BundleError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Joint j maps [joint_min[j], joint_max[j]] to [low, high]; image pixels map [0, 255] to the same.
struct Normalisation {
  std::vector<float> joint_min, joint_max;  // one per joint (satrrnn.joints), min < max
  float low = 0.1f, high = 0.9f;

  // Joint j from the robot's units to the model's range, and back.
  double normalise_joint(size_t j, double value) const {
    return low + (high - low) * (value - joint_min[j]) / (joint_max[j] - joint_min[j]);
  }
  double denormalise_joint(size_t j, double value) const {
    return joint_min[j] + (value - low) * (joint_max[j] - joint_min[j]) / (high - low);
  }
};

struct BundleInfo {
  JointConfig config;  // on saving, must be the model's own
  Normalisation normalisation;
  ErOptions er;  // defaults for requests that do not set them
  // Settings of the mask predictor (§5), defined there; stored and returned as they are.
  nlohmann::json mask_predictor = nlohmann::json::object();
  std::string card;  // the text of card.md
};

// config.json's "weights" entry. The file name is always model.safetensors.
struct WeightsEntry {
  DType dtype = DType::F32;  // F32 or F16
  std::string sha256;        // of the whole file, 64 lowercase hex digits
};

// What config.json holds; info.card stays empty (the card is card.md).
struct BundleConfig {
  BundleInfo info;
  WeightsEntry weights;
};

// Writes the four files into `dir`, creating it if needed and replacing files already there.
void save_bundle(const std::string& dir, JointModel& model, const Tokenizer& tokenizer,
                 const BundleInfo& info, DType dtype);

struct LoadedBundle {
  BundleInfo info;
  std::unique_ptr<JointModel> model;
  Tokenizer tokenizer;
  std::string weights_sha256;  // of model.safetensors: names this model's version
};
LoadedBundle load_bundle(const std::string& dir);

// config.json alone, for tests and the fuzz target. config_from_json validates everything that can
// be checked without the other files and throws BundleError on any malformed input.
nlohmann::json config_to_json(const BundleInfo& info, const WeightsEntry& weights);
BundleConfig config_from_json(const std::string& text);

}  // namespace slv
