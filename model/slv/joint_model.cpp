#include "slv/joint_model.h"

#include <algorithm>
#include <stdexcept>

namespace slv {
namespace {

// [B, T, ...] -> frames [from, from + count) of every sequence, as [B * count, ...].
Var frames(const Var& sequences, Index from, Index count) {
  Shape flat = sequences.shape();
  const Index batch = flat[0];
  flat.erase(flat.begin());
  flat[0] = batch * count;
  return ops::reshape(ops::slice(sequences, 1, from, count), flat);
}

// Mask over [B, T-1, rest...] targets: 1 where frame t + 1 lies inside the sequence.
Tensor target_mask(const std::vector<Index>& lengths, Index steps, Shape per_frame) {
  Index inner = numel(per_frame);
  Shape shape{static_cast<Index>(lengths.size()) * (steps - 1)};
  shape.insert(shape.end(), per_frame.begin(), per_frame.end());
  Tensor mask(shape);
  for (size_t b = 0; b < lengths.size(); ++b) {
    for (Index t = 0; t + 1 < std::min(lengths[b], steps); ++t) {
      mask.data.segment((b * (steps - 1) + t) * inner, inner).setOnes();
    }
  }
  return mask;
}

}  // namespace

JointModel::JointModel(const JointConfig& config, Rng& rng)
    : config_(config),
      satrrnn_(store_, config.satrrnn, rng),
      rwkv_(store_, config.rwkv, rng, "rwkv."),
      shared_(store_, config.slv, config.rwkv.n_embd, config.rwkv.n_layer, rng) {}

Var JointModel::language_loss(const std::vector<std::vector<int>>& instructions, const Var& slv,
                              float token_loss_cap) const {
  const FramedSentences framed = frame_sentences(instructions);
  return ops::cross_entropy(rwkv_.forward(framed.inputs, shared_.language_inputs(slv)),
                            framed.targets, token_loss_cap);
}

Losses JointModel::losses(const SequenceBatch& batch, const Var& slv, float frame_share,
                          float token_share) const {
  const SatrrnnConfig& c = config_.satrrnn;
  const Index b = batch.images.shape.at(0), steps = batch.images.shape.at(1), size = c.image_size;
  if (steps < 2) throw std::invalid_argument("training sequences need at least two frames");
  if (static_cast<Index>(batch.lengths.size()) != b ||
      static_cast<Index>(batch.instructions.size()) != b ||
      slv.shape() != Shape{b, config_.slv.dim}) {
    throw std::invalid_argument("batch parts disagree on the number of sequences");
  }
  if (!(batch.joint_feedback >= 0 && batch.joint_feedback <= 1))
    throw std::invalid_argument("the joint feedback must lie in [0, 1]");
  if (batch.joint_feedback_reset < 0)
    throw std::invalid_argument("the joint feedback's reset must not be negative");
  const Shape frame{b * steps, 3, size, size};
  const Var images(batch.images), joints(batch.joints);
  const Tensor& input_images = batch.input_images.numel() ? batch.input_images : batch.images;
  const Tensor& input_joints = batch.input_joints.numel() ? batch.input_joints : batch.joints;
  const Var encoded_points = satrrnn_.extract_points(Var(Tensor(frame, batch.masks_b.data)),
                                                     Var(Tensor(frame, batch.masks_c.data)));
  const Var encoded_features = satrrnn_.extract_features(Var(Tensor(frame, input_images.data)));
  const Var points = ops::reshape(encoded_points, {b, steps, c.points(), 2});
  const Var fed_joints(Tensor({b, steps, c.joints}, input_joints.data));
  // The LSTM runs over frames 0..T-2 with the SLV's context at every step.
  const Var context = shared_.motion_context(slv);
  std::vector<ops::LstmState> state = satrrnn_.initial_state(b);
  std::vector<Var> hidden;  // [B, 1, hidden] per step
  Var next_joints;          // [B * (T-1), joints]: per step with feedback, else after the loop
  const float f = batch.joint_feedback;
  if (f == 0) {
    // Teacher forcing: the transformer takes every frame in one call.
    const Var attended = ops::reshape(
        satrrnn_.attend(encoded_points, ops::reshape(fed_joints, {b * steps, c.joints})),
        {b, steps, c.tokens() * c.token_width});
    for (Index t = 0; t + 1 < steps; ++t) {
      const Var h = satrrnn_.recur(frames(attended, t, 1), context, state);
      hidden.push_back(ops::reshape(h, {b, 1, c.lstm_hidden}));
    }
  } else {
    // Feedback: a step's input waits for the prediction of the step before.
    std::vector<Var> predicted;  // [B, 1, joints] per step
    const Index reset = batch.joint_feedback_reset;
    for (Index t = 0; t + 1 < steps; ++t) {
      Var in = frames(fed_joints, t, 1);
      if (t > 0 && (reset == 0 || t % reset != 0)) {
        in = ops::add(ops::scale(in, 1 - f),
                      ops::scale(ops::reshape(predicted.back(), {b, c.joints}), f));
      }
      const Var h = satrrnn_.recur(satrrnn_.attend(frames(points, t, 1), in), context, state);
      hidden.push_back(ops::reshape(h, {b, 1, c.lstm_hidden}));
      predicted.push_back(ops::reshape(satrrnn_.predict_joints(h), {b, 1, c.joints}));
    }
    next_joints = ops::reshape(ops::concat(predicted, 1), {b * (steps - 1), c.joints});
  }
  const Var h = ops::reshape(ops::concat(hidden, 1), {b * (steps - 1), c.lstm_hidden});
  if (f == 0) next_joints = satrrnn_.predict_joints(h);
  const Var next_points = satrrnn_.predict_points(h);
  const Var features = ops::reshape(
      encoded_features, {b, steps, c.image_channels[2], c.feature_size(), c.feature_size()});
  const Var next_image = satrrnn_.decode(next_points, frames(features, 0, steps - 1));

  const Tensor joint_mask = target_mask(batch.lengths, steps, {c.joints});
  const Tensor point_mask = target_mask(batch.lengths, steps, {c.points(), 2});
  const Tensor image_mask = target_mask(batch.lengths, steps, {3, size, size});
  Losses l;
  l.joint = ops::mse(next_joints, frames(joints, 1, steps - 1), &joint_mask);
  // The encoder's points at t + 1 are a target with gradient (EIPL's "bidirectional" point loss).
  l.point = ops::mse(next_points, frames(points, 1, steps - 1), &point_mask);
  l.image = ops::mse(next_image, frames(images, 1, steps - 1), &image_mask);
  l.language = language_loss(batch.instructions, slv);
  const LossWeights& w = config_.weights;
  l.total = ops::add(ops::add(ops::scale(l.joint, w.joint * frame_share),
                              ops::scale(ops::add(l.image, l.point), w.sensory * frame_share)),
                     ops::scale(l.language, w.language * token_share));
  return l;
}

StepOutput JointModel::step(const Var& image, const Var& mask_b, const Var& mask_c,
                            const Var& joints, const Var& slv, std::vector<ops::LstmState>& state,
                            bool predict_image, std::vector<Tensor>* attention) const {
  const Var points = satrrnn_.extract_points(mask_b, mask_c);
  const Var h = satrrnn_.recur(satrrnn_.attend(points, joints, attention),
                               shared_.motion_context(slv), state);
  StepOutput out{satrrnn_.predict_joints(h), satrrnn_.predict_points(h), points, Var()};
  if (predict_image) out.image = satrrnn_.decode(out.points, satrrnn_.extract_features(image));
  return out;
}

}  // namespace slv
