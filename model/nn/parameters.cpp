#include "nn/parameters.h"

#include <cmath>
#include <stdexcept>

namespace slv {

Parameter& ParameterStore::add(const std::string& name, Tensor value) {
  if (contains(name)) throw std::invalid_argument("parameter '" + name + "' is already registered");
  index_[name] = params_.size();
  params_.emplace_back(name, std::move(value));
  return params_.back();
}

Parameter& ParameterStore::at(const std::string& name) {
  auto it = index_.find(name);
  if (it == index_.end()) throw std::out_of_range("no parameter named '" + name + "'");
  return params_[it->second];
}

const Parameter& ParameterStore::at(const std::string& name) const {
  return const_cast<ParameterStore*>(this)->at(name);
}

std::vector<Parameter*> ParameterStore::all(const std::string& prefix) {
  std::vector<Parameter*> out;
  for (Parameter& p : params_) {
    if (p.name().compare(0, prefix.size(), prefix) == 0) out.push_back(&p);
  }
  return out;
}

Index ParameterStore::count(const std::string& prefix) const {
  Index n = 0;
  for (const Parameter& p : params_) {
    if (p.name().compare(0, prefix.size(), prefix) == 0) n += p.value().numel();
  }
  return n;
}

void ParameterStore::set_frozen(const std::string& prefix, bool frozen) {
  for (Parameter* p : all(prefix)) p->set_frozen(frozen);
}

std::map<std::string, Tensor> ParameterStore::values() const {
  std::map<std::string, Tensor> out;
  for (const Parameter& p : params_) out.emplace(p.name(), p.value());
  return out;
}

void ParameterStore::assign(const std::map<std::string, Tensor>& values,
                            const std::string& prefix) {
  for (const auto& [name, tensor] : values) {
    if (!contains(prefix + name)) throw std::invalid_argument("unexpected tensor '" + name + "'");
  }
  const std::vector<Parameter*> targets = all(prefix);
  for (const Parameter* p : targets) {
    const std::string name = p->name().substr(prefix.size());
    auto it = values.find(name);
    if (it == values.end()) throw std::invalid_argument("missing tensor '" + name + "'");
    if (it->second.shape != p->value().shape) {
      throw std::invalid_argument("tensor '" + name + "' has shape " + to_string(it->second.shape) +
                                  ", the model needs " + to_string(p->value().shape));
    }
  }
  for (Parameter* p : targets) p->value() = values.at(p->name().substr(prefix.size()));
}

Tensor uniform(Shape shape, float low, float high, Rng& rng) {
  std::uniform_real_distribution<float> dist(low, high);
  Tensor t(std::move(shape));
  for (Index i = 0; i < t.numel(); ++i) t.data[i] = dist(rng);
  return t;
}

Tensor xavier_uniform(Shape shape, Index fan_in, Index fan_out, Rng& rng) {
  const float bound = std::sqrt(6.0f / static_cast<float>(fan_in + fan_out));
  return uniform(std::move(shape), -bound, bound, rng);
}

Tensor normal(Shape shape, float stddev, Rng& rng) {
  std::normal_distribution<float> dist(0.0f, stddev);
  Tensor t(std::move(shape));
  for (Index i = 0; i < t.numel(); ++i) t.data[i] = dist(rng);
  return t;
}

}  // namespace slv
