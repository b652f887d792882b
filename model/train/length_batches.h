// Batches of similar length, for the joint training (frames) and the language model (tokens).
#pragma once

#include <cstddef>
#include <vector>

#include "autodiff/tensor.h"
#include "nn/parameters.h"

namespace slv {

// One epoch's batches of item indices. A language model's batch is padded to its longest item,
// and a joint training's sequences run side by side on the threads, so batches of similar
// lengths waste less: the items are ordered by length plus uniform noise of up to
// `jitter` either way (which varies who shares a batch from one epoch to the next), cut into
// batches of `batch_size`, and the batches shuffled. On the 40 demonstrations (58-129 frames,
// batch 8) a jitter of 10 adds 10 % padding frames where random batches add 32 %.
// Throws std::invalid_argument for a batch size below 1 or a jitter that is negative or not finite.
std::vector<std::vector<size_t>> length_grouped_batches(const std::vector<Index>& lengths,
                                                        int batch_size, double jitter, Rng& rng);

// `order` cut into consecutive batches of `batch_size` (the last may be shorter), in order.
// Throws std::invalid_argument for a batch size below 1.
std::vector<std::vector<size_t>> consecutive_batches(const std::vector<size_t>& order,
                                                     int batch_size);

}  // namespace slv
