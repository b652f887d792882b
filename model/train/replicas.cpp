#include "train/replicas.h"

#include <omp.h>

#include <exception>
#include <stdexcept>

namespace slv {
namespace {

// True when two lists hold parameters of the same names and shapes in the same order.
bool same_parameters(const std::vector<Parameter*>& a, const std::vector<Parameter*>& b) {
  if (a.size() != b.size()) return false;
  for (size_t j = 0; j < a.size(); ++j) {
    if (a[j]->name() != b[j]->name() || a[j]->value().shape != b[j]->value().shape) return false;
  }
  return true;
}

}  // namespace

std::vector<Parameter*> joint_training_parameters(ParameterStore& store, Parameter* slvs) {
  store.set_frozen("rwkv.", true);
  std::vector<Parameter*> out;
  for (Parameter* p : store.all()) {
    if (!p->frozen()) out.push_back(p);
  }
  out.push_back(slvs);
  return out;
}

ModelReplicas::ModelReplicas(JointModel& model, Parameter& slvs, size_t count) {
  if (count < 1) throw std::invalid_argument("a model needs at least one copy");
  Rng unused(0);  // the copies' initial weights are overwritten before every step
  for (size_t i = 0; i < count; ++i) {
    Copy copy{&model, &slvs};
    if (i > 0) {
      owned_models_.push_back(std::make_unique<JointModel>(model.config(), unused));
      owned_slvs_.push_back(std::make_unique<Parameter>(slvs.name(), slvs.value()));
      copy = Copy{owned_models_.back().get(), owned_slvs_.back().get()};
    }
    copies_.push_back(copy);
    trained_.push_back(joint_training_parameters(copy.model->parameters(), copy.slvs));
    all_.push_back(copy.model->parameters().all());
    all_.back().push_back(copy.slvs);
    // The copies are paired parameter by parameter: a model with parameters of its own (frozen
    // beyond the RWKV, or added after it was made) would pair them wrongly.
    if (!same_parameters(all_[0], all_[i]) || !same_parameters(trained_[0], trained_[i]))
      throw std::invalid_argument("a copy of the model does not have the model's parameters");
  }
}

// Every value, the frozen RWKV too: it is set after the trainer is made (from a bundle or a
// language model), and copying all of a few MB costs about a millisecond a step.
void ModelReplicas::pull(size_t parts) {
  for (size_t i = 1; i < parts; ++i) {
    for (size_t j = 0; j < all_[0].size(); ++j) all_[i][j]->value() = all_[0][j]->value();
  }
}

void ModelReplicas::reduce(size_t parts) {
  for (size_t i = 1; i < parts; ++i) {
    for (size_t j = 0; j < trained_[0].size(); ++j) {
      const Var& from = trained_[i][j]->var();
      if (!from.has_grad()) continue;
      trained_[0][j]->var().grad().data += from.grad().data;
      from.zero_grad();
    }
  }
}

LossValues ModelReplicas::backward(const std::vector<SequenceBatch>& parts,
                                   const std::vector<int>& slv_rows) {
  if (slv_rows.size() != parts.size())
    throw std::invalid_argument("the parts and their SLV rows differ in number");
  // Each part's share of the batch's target frames and of its instruction tokens (with the end
  // of the text).
  std::vector<double> frame_share, token_share;
  double frames = 0, tokens = 0;
  for (const SequenceBatch& part : parts) {
    if (part.lengths.size() != 1 || part.instructions.size() != 1)
      throw std::invalid_argument("each part of a batch is one sequence");
    frame_share.push_back(double(part.lengths[0] - 1));
    token_share.push_back(double(part.instructions[0].size() + 1));
    frames += frame_share.back();
    tokens += token_share.back();
  }
  for (double& share : frame_share) share /= frames;
  for (double& share : token_share) share /= tokens;
  std::vector<Losses> losses(parts.size());
  run(parts.size(), [&](size_t i) {
    Tape tape;
    {
      Recording on(tape);
      const Var slv = ops::embedding(copies_[i].slvs->var(), {slv_rows[i]});
      losses[i] =
          copies_[i].model->losses(parts[i], slv, float(frame_share[i]), float(token_share[i]));
    }
    tape.backward(losses[i].total);
  });
  LossValues sum;
  for (size_t i = 0; i < parts.size(); ++i) {
    const auto value = [&](const Var& v) { return double(v.value().data[0]); };
    sum.total += value(losses[i].total);
    sum.joint += frame_share[i] * value(losses[i].joint);
    sum.image += frame_share[i] * value(losses[i].image);
    sum.point += frame_share[i] * value(losses[i].point);
    sum.language += token_share[i] * value(losses[i].language);
  }
  return sum;
}

void ModelReplicas::run(size_t parts, const std::function<void(size_t)>& body) {
  if (parts > copies_.size()) {
    throw std::invalid_argument(std::to_string(parts) + " parts for " +
                                std::to_string(copies_.size()) + " copies of the model");
  }
  pull(parts);
  std::vector<std::exception_ptr> errors(parts);
  const auto guarded = [&](size_t i) {
    try {
      body(i);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  };
  const int threads = static_cast<int>(std::min<size_t>(num_threads(), parts));
  if (threads <= 1) {
    // No parallel region: a single part keeps the ops' own threads.
    for (size_t i = 0; i < parts; ++i) guarded(i);
  } else {
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
    for (size_t i = 0; i < parts; ++i) guarded(i);
  }
  for (const std::exception_ptr& e : errors) {
    if (!e) continue;
    for (size_t i = 1; i < parts; ++i) {
      for (Parameter* p : trained_[i]) p->var().zero_grad();
    }
    std::rethrow_exception(e);
  }
  reduce(parts);
}

}  // namespace slv
