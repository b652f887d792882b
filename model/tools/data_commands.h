// slv-train's data subcommands: `corpus` (the paraphrase corpus for the tokenizer and the language
// model, and the held-out sentences) and `prepare` (recorded demonstrations into a prepared
// dataset with masks).
#pragma once

#include <string>

#include "perception/mask_predictor.h"

namespace slv::tools {

// In a prepared dataset folder: what it was prepared from and with which mask options.
inline constexpr char kPreparedStamp[] = "prepared_from.json";

struct CorpusArgs {
  std::string out = "corpus";
};

struct PrepareArgs {
  std::string demonstrations = "data/demonstrations";
  std::string out = "data/prepared";
  MaskOptions masks;
  bool force = false;
};

// Writes OUT/train.txt and OUT/test.txt, one sentence per line, and prints the counts.
void run_corpus(const CorpusArgs& args);

// Writes the prepared dataset to OUT, unless OUT/prepared_from.json shows that it was prepared
// from the same demonstrations (content hash) with the same mask options; then it says so and
// keeps it. Prints the frames per mask rule.
void run_prepare(const PrepareArgs& args);

}  // namespace slv::tools
