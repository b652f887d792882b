#include "train/training_state.h"

#include <sstream>
#include <stdexcept>

#include "io/safetensors.h"

namespace slv {

void save_training_state(const std::string& path, const RAdam& optimiser, const Rng& rng,
                         int epoch) {
  std::map<std::string, Tensor> tensors;
  for (size_t i = 0; i < optimiser.params().size(); ++i) {
    const std::string& name = optimiser.params()[i]->name();
    tensors.emplace("param." + name, optimiser.params()[i]->value());
    const RAdam::State& s = optimiser.state(i);
    if (s.step == 0) continue;  // never updated: zero moments
    tensors.emplace("radam.m." + name, s.m);
    tensors.emplace("radam.v." + name, s.v);
    // Exact in float up to 2^24 steps.
    tensors.emplace("radam.step." + name, Tensor::of({1}, {static_cast<float>(s.step)}));
  }
  std::ostringstream rng_state;
  rng_state << rng;
  save_safetensors(path, tensors,
                   {{"epoch", std::to_string(epoch)},
                    {"optimiser_steps", std::to_string(optimiser.steps())},
                    {"rng", rng_state.str()}},
                   DType::F32);
}

int load_training_state(const std::string& path, RAdam& optimiser, Rng& rng) {
  const SafetensorsFile file = load_safetensors(path);
  const auto tensor = [&](const std::string& name) -> const Tensor& {
    auto it = file.tensors.find(name);
    if (it == file.tensors.end())
      throw std::runtime_error(path + ": checkpoint lacks '" + name + "'");
    return it->second;
  };
  const auto meta = [&](const std::string& key) {
    auto it = file.metadata.find(key);
    if (it == file.metadata.end()) {
      throw std::runtime_error(path + ": checkpoint metadata lacks '" + key + "'");
    }
    return it->second;
  };
  for (size_t i = 0; i < optimiser.params().size(); ++i) {
    Parameter* p = optimiser.params()[i];
    const Tensor& value = tensor("param." + p->name());
    if (value.shape != p->value().shape) {
      throw std::runtime_error(path + ": '" + p->name() + "' has shape " + to_string(value.shape) +
                               ", the model needs " + to_string(p->value().shape));
    }
    RAdam::State s{0, Tensor(value.shape), Tensor(value.shape)};
    if (file.tensors.count("radam.m." + p->name())) {
      s = {static_cast<int64_t>(tensor("radam.step." + p->name()).data[0]),
           tensor("radam.m." + p->name()), tensor("radam.v." + p->name())};
    }
    p->value() = value;
    optimiser.set_state(i, std::move(s));
  }
  optimiser.set_steps(std::stoll(meta("optimiser_steps")));
  std::istringstream rng_state(meta("rng"));
  rng_state >> rng;
  return std::stoi(meta("epoch"));
}

}  // namespace slv
