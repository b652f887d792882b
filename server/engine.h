// The model behind the server: one loaded bundle and the conversions between what clients send
// (camera images of any size, joints in radians and metres, instructions as text) and what the
// model takes (normalised tensors, masks from the mask predictor, token ids). The HTTP layer only
// parses and formats; every model call goes through here, on the inference queue's one thread.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "bundle/bundle.h"
#include "perception/mask_predictor.h"
#include "slv/error_regression.h"

namespace slv::server {

// Masks a client sends instead of the predicted ones: one value per pixel of the model's image
// (non-zero = shown), for encoders (i-b) and (i-c).
struct ClientMasks {
  std::vector<uint8_t> b, c;
};

// What a session carries between steps: its instruction (for the mask predictor), SLV and the
// LSTM's state.
struct EpisodeState {
  std::string instruction;
  std::vector<float> slv;
  std::vector<std::vector<float>> lstm_h, lstm_c;  // per layer
  int steps = 0;                                   // steps taken so far
};

struct Point {
  double x = 0, y = 0;  // pixels of the model's image, (0, 0) the top-left corner
};

struct RegressRequest {
  std::string instruction;
  Image image;
  std::vector<double> joints;  // the robot's units (rad, m)
  std::optional<ClientMasks> masks;
  ErOptions er;
};

struct RegressResult {
  EpisodeState state;
  std::vector<float> losses, point_losses, language_losses;  // per iteration, then after the last
  std::vector<float> start_losses;    // the final loss from each start, zero's first
  int start = 0;                      // the start whose run was kept
  std::vector<Point> encoded_points;  // p_enc(0), 6 points
  std::string decoded_instruction;
  MaskRule mask_rule = MaskRule::NoRegion;  // of the predictor; client masks leave it unset
  bool client_masks = false;
  double masks_ms = 0, encode_ms = 0, regress_ms = 0, decode_ms = 0;
};

struct StepRequest {
  Image image;
  std::vector<double> joints;
  std::optional<ClientMasks> masks;
};

struct StepResult {
  std::vector<double> joint_targets;  // the robot's units
  std::vector<Point> predicted_points, encoded_points;
  int step = 0;  // the index of this step in the episode (0 = the first)
  double ms = 0;
};

// What a traced step also reports, for the analysis of the model (slv-sim trace): the
// transformer's self-attention weights, one [heads, tokens, tokens] tensor per layer (row i: how
// token i attends to each token; token 0 is the joints, 1..6 the attention points). The LSTM's
// state after the step is the EpisodeState's.
struct StepTrace {
  std::vector<Tensor> attention;
};

// A request the model cannot serve as it stands (wrong joint count, mask size, ...): the message
// is for the client.
class InvalidRequest : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

class Engine {
 public:
  // Takes the bundle; throws BundleError if its mask-predictor settings are malformed.
  explicit Engine(LoadedBundle bundle);

  RegressResult regress(const RegressRequest& request);
  // `trace`, when given, receives the step's internals; the step is the same without.
  StepResult step(EpisodeState& state, const StepRequest& request, StepTrace* trace = nullptr);

  const BundleInfo& info() const { return bundle_.info; }
  int image_size() const { return int(bundle_.info.config.satrrnn.image_size); }
  int joints() const { return int(bundle_.info.config.satrrnn.joints); }
  int slv_dim() const { return int(bundle_.info.config.slv.dim); }
  const MaskOptions& mask_options() const { return masks_; }
  // The weights' SHA-256: what state blobs and metadata name as the model's version.
  const std::string& model_version() const { return bundle_.weights_sha256; }

 private:
  // The normalised model inputs of one frame.
  struct Frame {
    Tensor image, mask_b, mask_c, joints;
    MaskRule rule = MaskRule::NoRegion;
    double masks_ms = 0;
  };
  Frame frame(const Image& image, const std::string& instruction,
              const std::optional<ClientMasks>& masks, const std::vector<double>& joints) const;
  std::vector<Point> to_pixels(const Tensor& points) const;

  LoadedBundle bundle_;
  MaskOptions masks_;
};

}  // namespace slv::server
