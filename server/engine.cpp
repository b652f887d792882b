#include "server/engine.h"

#include <chrono>
#include <cmath>

#include "perception/prepare_dataset.h"

namespace slv::server {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// The same values with a leading batch dimension of 1.
Tensor batch_of_one(const Tensor& t) {
  Shape shape{1};
  shape.insert(shape.end(), t.shape.begin(), t.shape.end());
  return Tensor(shape, t.data);
}

Tensor row(const std::vector<float>& values) {
  Tensor t(Shape{1, Index(values.size())});
  for (size_t i = 0; i < values.size(); ++i) t.data[Index(i)] = values[i];
  return t;
}

std::vector<float> values(const Tensor& t) {
  return {t.data.data(), t.data.data() + t.numel()};
}

}  // namespace

Engine::Engine(LoadedBundle bundle) : bundle_(std::move(bundle)) {
  // Serving never trains: no op computes a weight gradient.
  bundle_.model->parameters().set_frozen("", true);
  try {
    masks_ = parse_mask_options(bundle_.info.mask_predictor);
  } catch (const std::invalid_argument& e) {
    throw BundleError(std::string("config.json: mask_predictor: ") + e.what());
  }
  if (!bundle_.info.mask_predictor.contains("image_size")) masks_.image_size = image_size();
  if (masks_.image_size != image_size())
    throw BundleError("config.json: mask_predictor.image_size " +
                      std::to_string(masks_.image_size) + " differs from the model's " +
                      std::to_string(image_size()));
}

Engine::Frame Engine::frame(const Image& image, const std::string& instruction,
                            const std::optional<ClientMasks>& masks,
                            const std::vector<double>& joints) const {
  const Normalisation& n = bundle_.info.normalisation;
  if (int(joints.size()) != this->joints())
    throw InvalidRequest("joints must have " + std::to_string(this->joints()) + " values, got " +
                         std::to_string(joints.size()));
  Frame f;
  const auto start = Clock::now();
  MaskPrediction p;
  if (masks) {
    const size_t pixels = size_t(image_size()) * image_size();
    if (masks->b.size() != pixels || masks->c.size() != pixels)
      throw InvalidRequest("masks must have " + std::to_string(image_size()) + "x" +
                           std::to_string(image_size()) + " values each");
    p.image = resize_image(image, image_size(), image_size());
    p.masked_b = apply_mask(p.image, masks->b);
    p.masked_c = apply_mask(p.image, masks->c);
  } else {
    p = predict_masks(image, instruction, masks_);
    f.rule = p.rule;
  }
  const ModelImages m = model_images(p, n);
  f.masks_ms = ms_since(start);
  f.image = m.image, f.mask_b = m.masked_b, f.mask_c = m.masked_c;
  f.joints = Tensor(Shape{Index(joints.size())});
  for (size_t j = 0; j < joints.size(); ++j)
    f.joints.data[Index(j)] = float(n.normalise_joint(j, joints[j]));
  return f;
}

std::vector<Point> Engine::to_pixels(const Tensor& points) const {
  // Points are (x, y) in [0, 1] over the encoders' feature map, which three valid 3x3
  // convolutions leave 6 pixels smaller than the image: its cell i sees image pixels i..i+6.
  const double map = image_size() - 6, offset = 3.5;
  std::vector<Point> out;
  for (Index i = 0; i + 1 < points.numel(); i += 2)
    out.push_back({offset + points.data[i] * (map - 1), offset + points.data[i + 1] * (map - 1)});
  return out;
}

RegressResult Engine::regress(const RegressRequest& r) {
  const Frame f = frame(r.image, r.instruction, r.masks, r.joints);
  ErInput input{f.image, f.mask_b, f.mask_c, f.joints, bundle_.tokenizer.encode(r.instruction)};
  if (input.instruction.empty()) throw InvalidRequest("the instruction has no tokens");
  const ErResult er = error_regression(*bundle_.model, input, r.er);

  RegressResult out;
  out.state.instruction = r.instruction;
  out.state.slv = values(er.slv);
  for (const ops::LstmState& layer : bundle_.model->satrrnn().initial_state(1)) {
    out.state.lstm_h.push_back(values(layer.h.value()));
    out.state.lstm_c.push_back(values(layer.c.value()));
  }
  out.losses = er.losses;
  out.point_losses = er.point_losses;
  out.language_losses = er.language_losses;
  out.start_losses = er.start_losses;
  out.start = er.start;
  out.encoded_points = to_pixels(er.encoded_points);
  out.decoded_instruction = bundle_.tokenizer.decode(er.decoded);
  out.mask_rule = f.rule;
  out.client_masks = r.masks.has_value();
  out.masks_ms = f.masks_ms;
  out.encode_ms = er.encode_ms, out.regress_ms = er.regress_ms, out.decode_ms = er.decode_ms;
  return out;
}

StepResult Engine::step(EpisodeState& state, const StepRequest& r, StepTrace* trace) {
  const auto start = Clock::now();
  const Frame f = frame(r.image, state.instruction, r.masks, r.joints);
  std::vector<ops::LstmState> lstm = bundle_.model->satrrnn().initial_state(1);
  if (state.slv.size() != size_t(slv_dim()) || state.lstm_h.size() != lstm.size() ||
      state.lstm_c.size() != lstm.size())
    throw InvalidRequest("the episode state does not fit this model");
  for (size_t l = 0; l < lstm.size(); ++l) {
    if (state.lstm_h[l].size() != size_t(lstm[l].h.value().numel()) ||
        state.lstm_c[l].size() != size_t(lstm[l].c.value().numel()))
      throw InvalidRequest("the episode state does not fit this model");
    lstm[l] = {Var(row(state.lstm_h[l])), Var(row(state.lstm_c[l]))};
  }
  const StepOutput out =
      bundle_.model->step(Var(batch_of_one(f.image)), Var(batch_of_one(f.mask_b)),
                          Var(batch_of_one(f.mask_c)), Var(batch_of_one(f.joints)),
                          Var(row(state.slv)), lstm, false, trace ? &trace->attention : nullptr);
  if (trace) {
    for (Tensor& layer : trace->attention) layer.shape.erase(layer.shape.begin());  // batch of 1
  }

  StepResult result;
  const Normalisation& n = bundle_.info.normalisation;
  for (Index j = 0; j < out.joints.value().numel(); ++j)
    result.joint_targets.push_back(n.denormalise_joint(size_t(j), out.joints.value().data[j]));
  for (double v : result.joint_targets)
    if (!std::isfinite(v))
      throw std::runtime_error("the model produced a joint target that is not finite");
  result.predicted_points = to_pixels(out.points.value());
  result.encoded_points = to_pixels(out.encoded_points.value());
  for (size_t l = 0; l < lstm.size(); ++l) {
    state.lstm_h[l] = values(lstm[l].h.value());
    state.lstm_c[l] = values(lstm[l].c.value());
  }
  result.step = state.steps++;
  result.ms = ms_since(start);
  return result;
}

}  // namespace slv::server
