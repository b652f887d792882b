// Reads a sentence back into the meaning it names, for checking what a model decodes from an SLV
// (the evaluation's decoded instructions) without an exact match on the wording.
//
// Words are ASCII letters compared without regard to case; anything else separates them. The
// task is that of the paraphrase grammar's verb entries (text/paraphrase.h, both sides of the
// split) whose words occur: the head word, and a particle somewhere after it ("pick up the red
// cube", "pick it up"). A sentence with verbs of two tasks is ambiguous. The colours are the
// grammar's colour words (canonical names and synonyms) in order of mention: the first names the
// cube; for Stack the second names the base and must differ from the first. Other words (nouns,
// adverbs, "please", a third colour) do not matter.
#pragma once

#include <optional>
#include <string>

#include "text/paraphrase.h"

namespace slv {

// The meaning, or nullopt when no task verb, verbs of two tasks, too few colours, or a Stack of a
// cube onto its own colour.
std::optional<InstructionMeaning> interpret_instruction(const std::string& text);

}  // namespace slv
