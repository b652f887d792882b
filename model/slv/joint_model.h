// The whole model of the paper: SATrRNN and RWKV-4 joined by the shared
// latent variables, with the training losses (§4.4) and the control step.
#pragma once

#include <limits>
#include <vector>

#include "rwkv/rwkv.h"
#include "rwkv/sentences.h"
#include "satrrnn/satrrnn.h"
#include "slv/shared_latent.h"

namespace slv {

struct LossWeights {
  float joint = 1.0f;     // alpha
  float sensory = 0.1f;   // beta, on the image and the attention points
  float language = 0.1f;  // gamma
};

struct JointConfig {
  SatrrnnConfig satrrnn;
  RwkvConfig rwkv;
  SharedLatentConfig slv;
  LossWeights weights;
};

// B demonstrations padded to T frames; images and joints normalised to [0.1, 0.9].
struct SequenceBatch {
  Tensor images, masks_b, masks_c;  // [B, T, 3, S, S]
  Tensor joints;                    // [B, T, joints]
  // Noisy copies fed to the model as inputs while `images` and `joints` stay
  // the targets (training augmentation); empty means the clean ones.
  Tensor input_images, input_joints;
  std::vector<Index> lengths;                  // valid frames of each sequence, >= 2
  std::vector<std::vector<int>> instructions;  // token ids of each sequence's instruction
  // The share of the model's own prediction in each step's input joints after the first: step t
  // is fed (1 - f) * input_joints[t] + f * (what step t - 1 predicted), with the gradient through
  // the prediction. 0 is teacher forcing (the paper, EIPL); 1 is the closed loop of control.
  float joint_feedback = 0;
  // With feedback, every step t that is a multiple of this is fed input_joints[t] alone again, so
  // the loop runs closed over windows of this many steps from the recorded joints (0: never).
  int joint_feedback_reset = 0;
};

struct Losses {
  Var joint, image, point, language;  // each one value
  Var total;                          // alpha*joint + beta*(image + point) + gamma*language
};

// What one control step predicts for a batch of episodes.
struct StepOutput {
  Var joints;          // next joints [B, joints]
  Var points;          // next attention points [B, 6, 2]
  Var encoded_points;  // the points extracted from this frame [B, 6, 2]
  Var image;           // next image [B, 3, S, S], only when asked for
};

class JointModel {
 public:
  JointModel(const JointConfig& config, Rng& rng);
  JointModel(const JointModel&) = delete;
  JointModel& operator=(const JointModel&) = delete;

  const JointConfig& config() const { return config_; }
  ParameterStore& parameters() { return store_; }
  const Satrrnn& satrrnn() const { return satrrnn_; }
  const Rwkv& rwkv() const { return rwkv_; }
  const SharedLatent& shared_latent() const { return shared_; }

  // Frames 0..T-2 predict frames 1..T-1 (sarnn.md §2), teacher-forced unless the batch asks for
  // joint feedback, and the RWKV, steered by the SLV, reconstructs each instruction. slv [B, dim].
  // With shares, `total` scales the joint, image and point terms by `frame_share` and the
  // language term by `token_share`: a batch split into parts, each given its share of the
  // batch's target frames and instruction tokens, then sums to the whole batch's total.
  Losses losses(const SequenceBatch& batch, const Var& slv, float frame_share = 1,
                float token_share = 1) const;
  // The language term alone: mean token cross-entropy of the instructions under slv [B, dim],
  // each token's counted at most at `token_loss_cap` (ops::cross_entropy).
  Var language_loss(const std::vector<std::vector<int>>& instructions, const Var& slv,
                    float token_loss_cap = std::numeric_limits<float>::infinity()) const;

  // One step of motion generation from the current frame; `state` (from
  // satrrnn().initial_state) carries the LSTM across steps. `attention`, when
  // given, receives the transformer's weights as Satrrnn::attend reports them.
  StepOutput step(const Var& image, const Var& mask_b, const Var& mask_c, const Var& joints,
                  const Var& slv, std::vector<ops::LstmState>& state, bool predict_image,
                  std::vector<Tensor>* attention = nullptr) const;

 private:
  JointConfig config_;
  ParameterStore store_;
  Satrrnn satrrnn_;
  Rwkv rwkv_;
  SharedLatent shared_;
};

}  // namespace slv
