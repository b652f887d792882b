// How sentences are framed for the language model: it reads BOS + sentence and
// predicts sentence + EOS, so it also learns to start and to stop. GPT-NeoX's
// <|endoftext|> (id 0) serves as both, as in RWKV-4's own training.
#pragma once

#include <vector>

namespace slv {

constexpr int kEndOfText = 0;

struct FramedSentences {
  std::vector<std::vector<int>> inputs;  // BOS + sentence, padded with EOS to a common length
  std::vector<int> targets;              // sentence + EOS, padded with -1 (ignored), row after row
};

FramedSentences frame_sentences(const std::vector<std::vector<int>>& sentences);

}  // namespace slv
