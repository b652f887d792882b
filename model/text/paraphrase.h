// Paraphrases of the three task instructions, for instruction augmentation in training and for
// measuring language generalisation on held-out wording. A small grammar enumerates them; every
// sentence carries its derivation (the grammar entries it was built from) so that tests and
// evaluation can reason about what a sentence contains without parsing it back.
//
// The train/test split, fixed in the grammar tables (paraphrase.cpp):
//
// clang-format off
//   slot        Train                                            Test (held out)
//   Lift verb   lift, lift up, pick up, raise, hoist             elevate, heave up
//   Roll verb   roll, roll over, tip over, topple, turn over     flip over, overturn
//   Stack verb  stack X to Y, stack X on Y, stack X onto Y,      set X on Y,
//               put X on Y, put X on top of Y, place X on Y      balance X on top of Y,
//                                                                pile X onto Y
//   noun        cube, block, box; for the Stack base also        brick, piece
//               "one" ("... on the green one") or none
//               ("... to the green")
//   adverb      carefully, gently, slowly                        cautiously, steadily
//   structure   imperative    "Lift the red cube [adverb]"       can_you       "Can you ...?"
//               please_first  "Please ..."                       like_you_to   "I would like you to ..."
//               please_last   "..., please"                      go_ahead_and  "Go ahead and ..."
//               could_you     "Could you ...?"                   grab_and      "Grab the red cube and lift it"
//               want_you_to   "I want you to ..."
//               adverb_first  "Carefully lift the red cube"
//               take_and      "Take the red cube and lift it"
//   colour      shared by both sides: red, crimson, scarlet; green, lime, emerald; blue, navy, cobalt
// clang-format on
//
// The rules that keep the sets small (the full product would be thousands per meaning):
//  * Train sentences use Train entries only. A Test sentence holds out exactly one entry (verb,
//    noun, adverb or structure) and takes the rest from Train, so a failure on it can be pinned
//    on one kind of novelty; Test sentences carry no Train adverb.
//  * Adverbs go only at the end of the imperative (optional) and at the front of adverb_first
//    (required there).
//  * Colours are their canonical names, except that each bare imperative (no adverb) appears once
//    more with one colour word swapped for a synonym; the synonym (and, for Stack, whether the
//    cube's or the base's colour is swapped) cycles with the count of bare imperatives emitted so
//    far. The canonical name thus stays by far the most frequent word for each colour.
//  * The Stack base is named as "the green" (as in the paper), "the green <same noun>" or "the
//    green one", in rotation by the sum of the verb, noun, structure and adverb indices mod 3, so
//    all three forms meet every verb and noun without tripling the set.
//  * Every Stack sentence names the cube to move before the base: a downstream mask predictor
//    assigns regions by the order in which colours are mentioned.
#pragma once

#include <string>
#include <vector>

namespace slv {

enum class InstructionTask { Lift, Roll, Stack };

// "lift", "roll" or "stack".
const char* task_name(InstructionTask task);

struct InstructionMeaning {
  InstructionTask task;
  std::string cube;  // "red", "green" or "blue"
  std::string base;  // Stack only: the cube to stack onto, different from cube; empty otherwise
};

bool operator==(const InstructionMeaning& a, const InstructionMeaning& b);
bool operator!=(const InstructionMeaning& a, const InstructionMeaning& b);

// The 12 meanings: Lift and Roll of each colour, then Stack of each ordered pair of distinct
// colours.
std::vector<InstructionMeaning> all_meanings();

// The paper's wording: "Lift the red cube", "Roll the blue cube", "Stack the red cube to the
// green". Throws std::invalid_argument for a meaning outside all_meanings().
std::string canonical_instruction(const InstructionMeaning& meaning);

enum class ParaphraseSplit { Train, Test };

struct ColourWord {
  std::string word;    // as written in the sentence, e.g. "crimson"
  std::string colour;  // the canonical colour it denotes, e.g. "red"
};

// Which grammar entries built a sentence, as recorded by the generator.
struct ParaphraseDerivation {
  std::string verb;                 // verb entry, its words in order: "pick up", "put on top of"
  InstructionTask verb_task;        // the task the verb entry belongs to
  std::string noun;                 // noun entry naming the cube to move
  std::string base_noun;            // Stack: "cube", "one", ... or empty when elided; else empty
  std::vector<ColourWord> colours;  // in the order they appear in the sentence
  std::string adverb;               // empty when there is none
  std::string structure;            // structure id, as in the table above
};

struct Paraphrase {
  std::string text;
  InstructionMeaning meaning;
  ParaphraseSplit split;
  ParaphraseDerivation derivation;
};

// The grammar's vocabulary, for reading sentences back (text/instruction_reading.h).
struct VerbForm {
  InstructionTask task;
  std::string head;      // "pick"
  std::string particle;  // "up" in "pick up"; empty when there is none
  std::string prep;      // Stack: the words that introduce the base, "on top of"; else empty
  ParaphraseSplit split;
};
// Every verb entry of both sides of the split, in table order.
std::vector<VerbForm> verb_forms();
// Every colour word: each canonical name and its synonyms, in table order.
std::vector<ColourWord> colour_words();

// Every sentence the grammar gives the meaning on that side of the split, without duplicates, in
// a fixed order (structure, then verb, noun and adverb in table order, a synonym variant right
// after its bare imperative). The first Train sentence is canonical_instruction(meaning).
// Throws std::invalid_argument for a meaning outside all_meanings().
std::vector<Paraphrase> generate_paraphrases(const InstructionMeaning& meaning,
                                             ParaphraseSplit split);

}  // namespace slv
