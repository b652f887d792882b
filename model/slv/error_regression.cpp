#include "slv/error_regression.h"

#include <chrono>
#include <limits>
#include <optional>
#include <stdexcept>

#include "optim/gradient_clip.h"
#include "optim/radam.h"

namespace slv {
namespace {

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
      .count();
}

// Freezes every weight of the model while alive and restores the flags after.
class FrozenWeights {
 public:
  explicit FrozenWeights(ParameterStore& store) : params_(store.all()) {
    for (Parameter* p : params_) {
      was_frozen_.push_back(p->frozen());
      p->set_frozen(true);
    }
  }
  ~FrozenWeights() {
    for (size_t i = 0; i < params_.size(); ++i) params_[i]->set_frozen(was_frozen_[i]);
  }

 private:
  std::vector<Parameter*> params_;
  std::vector<bool> was_frozen_;
};

Var as_batch_of_one(const Tensor& t) {
  Shape shape = t.shape;
  shape.insert(shape.begin(), 1);
  return Var(Tensor(shape, t.data));
}

// One regression from `start` [1, dim]: the SLV and its loss curves.
struct Run {
  Tensor slv;
  std::vector<float> losses, point_losses, language_losses;
};

Run regress_from(JointModel& model, const Var& attended, const Var& points,
                 const std::vector<int>& instruction, const Tensor& start,
                 const ErOptions& options) {
  Parameter slv("slv", start);
  RAdamOptions radam;
  radam.lr = options.learning_rate;
  RAdam optimiser({&slv}, radam);
  const float cap = options.token_loss_cap > 0 ? float(options.token_loss_cap)
                                               : std::numeric_limits<float>::infinity();
  Run run;
  for (int i = 0; i <= options.iterations; ++i) {
    const bool update = i < options.iterations;  // the last pass only measures the result
    Tape tape;
    Var point_loss, language_loss, loss;
    {
      std::optional<Recording> on;
      if (update) on.emplace(tape);
      auto state = model.satrrnn().initial_state(1);
      const Var h =
          model.satrrnn().recur(attended, model.shared_latent().motion_context(slv.var()), state);
      point_loss = ops::mse(model.satrrnn().predict_points(h), points);
      language_loss = model.language_loss({instruction}, slv.var(), cap);
      loss = ops::add(point_loss, language_loss);
    }
    run.losses.push_back(loss.value().data[0]);
    run.point_losses.push_back(point_loss.value().data[0]);
    run.language_losses.push_back(language_loss.value().data[0]);
    if (update) {
      tape.backward(loss);
      clip_gradient_norm({&slv}, options.max_gradient_norm);
      optimiser.step();
      optimiser.zero_grad();
    }
  }
  run.slv = slv.value();
  return run;
}

}  // namespace

ErResult error_regression(JointModel& model, const ErInput& input, const ErOptions& options) {
  if (options.iterations < 0 || !(options.learning_rate > 0)) {
    throw std::invalid_argument(
        "error regression needs iterations >= 0 and a positive learning rate");
  }
  const SatrrnnConfig& c = model.config().satrrnn;
  const Shape frame{3, c.image_size, c.image_size};
  if (input.image.shape != frame || input.mask_b.shape != frame || input.mask_c.shape != frame ||
      input.joints.shape != Shape{c.joints}) {
    throw std::invalid_argument(
        "error regression input does not match the model's image and joint sizes");
  }
  FrozenWeights frozen(model.parameters());
  ErResult result;

  // The point encoders and the transformer do not depend on the SLV: run them
  // once. The image encoder feeds only the image decoder, which the ER skips.
  auto start = std::chrono::steady_clock::now();
  const Var points =
      model.satrrnn().extract_points(as_batch_of_one(input.mask_b), as_batch_of_one(input.mask_c));
  const Var attended = model.satrrnn().attend(points, as_batch_of_one(input.joints));
  result.encoded_points = Tensor({c.points(), 2}, points.value().data);
  result.encode_ms = ms_since(start);

  start = std::chrono::steady_clock::now();
  const Index dim = model.config().slv.dim;
  std::vector<Tensor> starts{Tensor({1, dim})};
  // No iterations is no regression: the SLV stays zero (Table II's "without ER").
  const std::vector<std::vector<float>> none;
  for (const std::vector<float>& values : options.iterations > 0 ? options.starts : none) {
    if (Index(values.size()) != dim) {
      throw std::invalid_argument("an error regression start has " + std::to_string(values.size()) +
                                  " values where the SLV has " + std::to_string(dim));
    }
    Tensor t({1, dim});
    for (Index k = 0; k < dim; ++k) t.data[k] = values[size_t(k)];
    starts.push_back(std::move(t));
  }
  Run best;
  for (size_t s = 0; s < starts.size(); ++s) {
    Run run = regress_from(model, attended, points, input.instruction, starts[s], options);
    result.start_losses.push_back(run.losses.back());
    if (s == 0 || run.losses.back() < best.losses.back()) {
      best = std::move(run);
      result.start = int(s);
    }
  }
  result.losses = std::move(best.losses);
  result.point_losses = std::move(best.point_losses);
  result.language_losses = std::move(best.language_losses);
  result.slv = Tensor({dim}, best.slv.data);
  result.regress_ms = ms_since(start);

  start = std::chrono::steady_clock::now();
  result.decoded = decode_instruction(model, result.slv, options.max_decoded_tokens);
  result.decode_ms = ms_since(start);
  return result;
}

std::vector<int> decode_instruction(const JointModel& model, const Tensor& slv, int max_tokens) {
  const Var slv_batch = as_batch_of_one(slv);
  const std::vector<Var> steer = model.shared_latent().language_inputs(slv_batch);
  RwkvState state = model.rwkv().initial_state(1);
  std::vector<int> out;
  int token = kEndOfText;
  for (int i = 0; i < max_tokens; ++i) {
    const Tensor logits = model.rwkv().forward({{token}}, steer, &state).value();
    Index best = 0;
    logits.data.maxCoeff(&best);
    token = static_cast<int>(best);
    if (token == kEndOfText) break;
    out.push_back(token);
  }
  return out;
}

}  // namespace slv
