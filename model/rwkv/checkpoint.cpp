#include "rwkv/checkpoint.h"

#include <stdexcept>
#include <utility>

namespace slv {
namespace {

// Hugging Face and BlinkDL spellings of the same name parts (convert_rwkv_checkpoint_to_hf.py).
const std::pair<const char*, const char*> kRenames[] = {
    {"embeddings.", "emb."},
    {"blocks.0.pre_ln.", "blocks.0.ln0."},
    {".attention.", ".att."},
    {".feed_forward.", ".ffn."},
    {".time_mix_key", ".time_mix_k"},
    {".time_mix_value", ".time_mix_v"},
    {".time_mix_receptance", ".time_mix_r"},
};
const std::string kHfPrefix = "rwkv.";

std::string replace_first(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

std::string hf_name(const std::string& blinkdl) {
  if (blinkdl == "head.weight") return blinkdl;
  std::string name = blinkdl;
  for (const auto& [hf, bl] : kRenames) name = replace_first(name, bl, hf);
  return kHfPrefix + name;
}

bool is_time_vector(const std::string& name) {
  return name.find(".time_") != std::string::npos;
}

}  // namespace

std::string blinkdl_name(const std::string& hf) {
  if (hf == "head.weight") return hf;
  if (hf.compare(0, kHfPrefix.size(), kHfPrefix) != 0) {
    throw std::invalid_argument("tensor '" + hf + "' lacks the Hugging Face prefix 'rwkv.'");
  }
  std::string name = hf.substr(kHfPrefix.size());
  for (const auto& [from, to] : kRenames) name = replace_first(name, from, to);
  return name;
}

RwkvCheckpoint read_rwkv_checkpoint(const SafetensorsFile& file) {
  RwkvCheckpoint ckpt;
  for (const auto& [name, tensor] : file.tensors) {
    if (name.compare(0, kHfPrefix.size(), kHfPrefix) == 0)
      ckpt.naming = RwkvCheckpoint::Naming::HuggingFace;
  }
  for (const auto& [name, tensor] : file.tensors) {
    const std::string own =
        ckpt.naming == RwkvCheckpoint::Naming::HuggingFace ? blinkdl_name(name) : name;
    Tensor t = tensor;
    if (is_time_vector(own)) {
      // (1, 1, C) in both namings; the model keeps [C].
      if (t.rank() == 3 && t.shape[0] == 1 && t.shape[1] == 1) t.shape = {t.shape[2]};
      if (t.rank() != 1)
        throw std::invalid_argument("tensor '" + name + "' should be a vector, got " +
                                    to_string(tensor.shape));
    }
    if (!ckpt.weights.emplace(own, std::move(t)).second) {
      throw std::invalid_argument("tensor '" + name + "' appears twice under different namings");
    }
  }
  auto shape_of = [&](const std::string& name) -> const Shape& {
    auto it = ckpt.weights.find(name);
    if (it == ckpt.weights.end())
      throw std::invalid_argument("not an RWKV-4 checkpoint: no tensor '" + name + "'");
    return it->second.shape;
  };
  const Shape& emb = shape_of("emb.weight");
  if (emb.size() != 2) throw std::invalid_argument("emb.weight must be a matrix");
  ckpt.config.vocab = static_cast<int>(emb[0]);
  ckpt.config.n_embd = static_cast<int>(emb[1]);
  int layers = 0;
  while (ckpt.weights.count("blocks." + std::to_string(layers) + ".ln1.weight")) ++layers;
  if (layers == 0) throw std::invalid_argument("not an RWKV-4 checkpoint: no blocks.0.ln1.weight");
  ckpt.config.n_layer = layers;
  ckpt.config.ffn = static_cast<int>(shape_of("blocks.0.ffn.key.weight")[0]);
  return ckpt;
}

RwkvCheckpoint load_rwkv_checkpoint(const std::string& path) {
  try {
    return read_rwkv_checkpoint(load_safetensors(path));
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

SafetensorsFile rwkv_checkpoint_file(ParameterStore& store, const Rwkv& rwkv,
                                     RwkvCheckpoint::Naming naming) {
  SafetensorsFile file;
  for (Parameter* p : store.all(rwkv.prefix())) {
    const std::string own = p->name().substr(rwkv.prefix().size());
    Tensor t = p->value();
    if (is_time_vector(own)) t.shape = {1, 1, t.numel()};
    file.tensors.emplace(naming == RwkvCheckpoint::Naming::HuggingFace ? hf_name(own) : own,
                         std::move(t));
  }
  return file;
}

}  // namespace slv
