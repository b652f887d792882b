// Model configurations shared by the tests: the SATrRNN of Table I with a
// tiny RWKV, so that a test builds and runs a whole joint model in milliseconds.
#pragma once

#include "slv/joint_model.h"

namespace slv::testing_models {

inline JointConfig small_joint_config() {
  JointConfig c;
  c.rwkv = RwkvConfig{2, 16, 32, 0};
  return c;
}

}  // namespace slv::testing_models
