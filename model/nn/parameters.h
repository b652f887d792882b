// Named parameters of a model, in creation order.
//
// Layers register their weights here under dotted names ("blocks.0.att.key.weight"),
// which are also the names in model.safetensors, so saving, loading, freezing a
// sub-model and counting parameters all work on names.
#pragma once

#include <deque>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "autodiff/tape.h"

namespace slv {

class ParameterStore {
 public:
  // Registers a new trainable parameter; throws if the name is taken.
  Parameter& add(const std::string& name, Tensor value);
  // The parameter called `name`; throws naming it when there is none.
  Parameter& at(const std::string& name);
  const Parameter& at(const std::string& name) const;
  bool contains(const std::string& name) const { return index_.count(name) != 0; }

  // All parameters in creation order; with a prefix, those whose name starts with it.
  std::vector<Parameter*> all(const std::string& prefix = "");
  // Number of scalar weights (of the parameters under `prefix`).
  Index count(const std::string& prefix = "") const;
  void set_frozen(const std::string& prefix, bool frozen);

  // A copy of every value, keyed by name (what a checkpoint stores).
  std::map<std::string, Tensor> values() const;
  // Sets every parameter under `prefix` from `values`, which are keyed by the
  // name without the prefix. Throws, naming the tensor, when one is missing,
  // has another shape, or is not a parameter of this store; nothing is
  // changed then.
  void assign(const std::map<std::string, Tensor>& values, const std::string& prefix = "");

 private:
  std::deque<Parameter> params_;  // a deque keeps references stable as it grows
  std::map<std::string, size_t> index_;
};

// The random source of weight initialisation and noise; seeded for reproducibility.
using Rng = std::mt19937_64;

// Uniform(-bound, bound) with bound = sqrt(6 / (fan_in + fan_out)) (Glorot & Bengio).
Tensor xavier_uniform(Shape shape, Index fan_in, Index fan_out, Rng& rng);
Tensor uniform(Shape shape, float low, float high, Rng& rng);
Tensor normal(Shape shape, float stddev, Rng& rng);

}  // namespace slv
