// A model bundle the simulator can drive through slv-server: the default SATrRNN (64x64 images,
// 7 arm joints + gripper, the Panda's joint ranges) with a small RWKV, random weights, and a
// tokenizer trained on the Train paraphrases.
#pragma once

#include <string>
#include <vector>

#include "bundle/bundle.h"
#include "scene.h"
#include "text/paraphrase.h"

namespace slv::sim {

inline void write_sim_bundle(const std::string& dir, int er_iterations = 3) {
  BundleInfo info;
  info.config.rwkv = RwkvConfig{2, 32, 400, 64};
  info.normalisation.joint_min.assign(kJointLower.begin(), kJointLower.end());
  info.normalisation.joint_max.assign(kJointUpper.begin(), kJointUpper.end());
  info.er.iterations = er_iterations;
  std::vector<std::string> corpus;
  for (const InstructionMeaning& m : all_meanings())
    for (const Paraphrase& p : generate_paraphrases(m, ParaphraseSplit::Train))
      corpus.push_back(p.text);
  Rng rng(4);
  JointModel model(info.config, rng);
  save_bundle(dir, model, Tokenizer::train(corpus, 400, {"<|endoftext|>"}), info, DType::F32);
}

}  // namespace slv::sim
