// RWKV-4 checkpoints in safetensors, in either of the two public namings:
// BlinkDL's (emb.weight, blocks.0.ln0.*, blocks.N.att.time_mix_k, ...) and
// Hugging Face transformers' (rwkv.embeddings.weight, rwkv.blocks.0.pre_ln.*,
// rwkv.blocks.N.attention.time_mix_key, ...). Both store time_decay raw and
// time_mix vectors as (1, 1, C); they are returned in the model's own naming
// (BlinkDL's, vectors as [C]) with the architecture read off the shapes.
#pragma once

#include <map>
#include <string>

#include "io/safetensors.h"
#include "rwkv/rwkv.h"

namespace slv {

struct RwkvCheckpoint {
  enum class Naming { BlinkDL, HuggingFace };
  Naming naming = Naming::BlinkDL;
  RwkvConfig config;
  std::map<std::string, Tensor> weights;  // BlinkDL names
};

// Throws std::invalid_argument naming the offending tensor when the file is
// not an RWKV-4 checkpoint in one of the two namings.
RwkvCheckpoint read_rwkv_checkpoint(const SafetensorsFile& file);
RwkvCheckpoint load_rwkv_checkpoint(const std::string& path);

// The BlinkDL name of a Hugging Face tensor name ("rwkv.blocks.3.attention.key.weight"
// -> "blocks.3.att.key.weight").
std::string blinkdl_name(const std::string& hf_name);

// Writes `rwkv`'s weights in the given naming (for conversion and tests).
SafetensorsFile rwkv_checkpoint_file(ParameterStore& store, const Rwkv& rwkv,
                                     RwkvCheckpoint::Naming naming);

}  // namespace slv
