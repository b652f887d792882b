// Checkpoints of an optimisation run, shared by the joint and the language-model
// trainers: every parameter the optimiser steps (value and RAdam moments), the
// epoch, the optimiser's step count and the random state, in one safetensors
// file. Restoring all of it makes a resumed run bit-identical to an
// uninterrupted one.
#pragma once

#include <string>

#include "nn/parameters.h"
#include "optim/radam.h"

namespace slv {

void save_training_state(const std::string& path, const RAdam& optimiser, const Rng& rng,
                         int epoch);
// Restores the parameters, the optimiser and `rng`; returns the epoch. Throws
// std::runtime_error naming the file and the missing or misshapen entry.
int load_training_state(const std::string& path, RAdam& optimiser, Rng& rng);

}  // namespace slv
