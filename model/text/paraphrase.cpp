#include "text/paraphrase.h"

#include <cctype>
#include <cstddef>
#include <initializer_list>
#include <iterator>
#include <stdexcept>

namespace slv {
namespace {

constexpr ParaphraseSplit kTrain = ParaphraseSplit::Train;
constexpr ParaphraseSplit kTest = ParaphraseSplit::Test;

struct VerbEntry {
  InstructionTask task;
  const char* head;
  // Of a phrasal verb: it precedes a noun object but must follow a pronoun ("pick it up").
  const char* particle;
  const char* prep;  // Stack: introduces the base
  ParaphraseSplit split;
};

// Within a task, Train entries first: the first is the paper's verb, so that the canonical
// instruction comes first. Each held-out verb has a head word no Train sentence contains, so
// "held out" holds word by word, not only entry by entry.
constexpr VerbEntry kVerbs[] = {
    {InstructionTask::Lift, "lift", "", "", kTrain},
    {InstructionTask::Lift, "lift", "up", "", kTrain},
    {InstructionTask::Lift, "pick", "up", "", kTrain},
    {InstructionTask::Lift, "raise", "", "", kTrain},
    {InstructionTask::Lift, "hoist", "", "", kTrain},
    {InstructionTask::Lift, "elevate", "", "", kTest},
    {InstructionTask::Lift, "heave", "up", "", kTest},
    {InstructionTask::Roll, "roll", "", "", kTrain},
    {InstructionTask::Roll, "roll", "over", "", kTrain},
    {InstructionTask::Roll, "tip", "over", "", kTrain},
    {InstructionTask::Roll, "topple", "", "", kTrain},
    {InstructionTask::Roll, "turn", "over", "", kTrain},
    {InstructionTask::Roll, "flip", "over", "", kTest},
    {InstructionTask::Roll, "overturn", "", "", kTest},
    {InstructionTask::Stack, "stack", "", "to", kTrain},
    {InstructionTask::Stack, "stack", "", "on", kTrain},
    {InstructionTask::Stack, "stack", "", "onto", kTrain},
    {InstructionTask::Stack, "put", "", "on", kTrain},
    {InstructionTask::Stack, "put", "", "on top of", kTrain},
    {InstructionTask::Stack, "place", "", "on", kTrain},
    {InstructionTask::Stack, "set", "", "on", kTest},
    {InstructionTask::Stack, "balance", "", "on top of", kTest},
    {InstructionTask::Stack, "pile", "", "onto", kTest},
};

struct WordEntry {
  const char* word;
  ParaphraseSplit split;
};

constexpr WordEntry kNouns[] = {
    {"cube", kTrain}, {"block", kTrain}, {"box", kTrain}, {"brick", kTest}, {"piece", kTest},
};

// The anaphor for the Stack base; it is no noun of its own, so never names the cube to move.
constexpr const char* kBaseAnaphor = "one";

constexpr WordEntry kAdverbs[] = {
    {"carefully", kTrain}, {"gently", kTrain},  {"slowly", kTrain},
    {"cautiously", kTest}, {"steadily", kTest},
};

struct ColourEntry {
  const char* name;
  const char* synonyms[2];
};

// Synonyms a CSS/X11 colour table or everyday usage maps to the colour, so that a colour-name
// lookup downstream resolves them. Both sides of the split share them.
constexpr ColourEntry kColours[] = {
    {"red", {"crimson", "scarlet"}},
    {"green", {"lime", "emerald"}},
    {"blue", {"navy", "cobalt"}},
};

enum class AdverbSlot { None, End, Front };  // End is optional, Front required
enum class Shape { Plain, TakeAnd };

struct StructureEntry {
  const char* id;
  Shape shape;
  // Plain: the words before the verb phrase. TakeAnd: the verb of the first clause, which
  // introduces the cube so that the task verb takes "it".
  const char* prefix;
  const char* suffix;  // attached right after the verb phrase, hence the comma's own spacing
  AdverbSlot adverb;
  bool colour_synonyms;  // whether its bare form also appears with a colour synonym
  ParaphraseSplit split;
};

// No structure fronts the base: the cube to move is always mentioned first.
constexpr StructureEntry kStructures[] = {
    {"imperative", Shape::Plain, "", "", AdverbSlot::End, true, kTrain},
    {"please_first", Shape::Plain, "please", "", AdverbSlot::None, false, kTrain},
    {"please_last", Shape::Plain, "", ", please", AdverbSlot::None, false, kTrain},
    {"could_you", Shape::Plain, "could you", "?", AdverbSlot::None, false, kTrain},
    {"want_you_to", Shape::Plain, "I want you to", "", AdverbSlot::None, false, kTrain},
    {"adverb_first", Shape::Plain, "", "", AdverbSlot::Front, false, kTrain},
    {"take_and", Shape::TakeAnd, "take", "", AdverbSlot::None, false, kTrain},
    {"can_you", Shape::Plain, "can you", "?", AdverbSlot::None, false, kTest},
    {"like_you_to", Shape::Plain, "I would like you to", "", AdverbSlot::None, false, kTest},
    {"go_ahead_and", Shape::Plain, "go ahead and", "", AdverbSlot::None, false, kTest},
    {"grab_and", Shape::TakeAnd, "grab", "", AdverbSlot::None, false, kTest},
};

int colour_index(const std::string& name) {
  for (std::size_t i = 0; i < std::size(kColours); ++i) {
    if (name == kColours[i].name) return static_cast<int>(i);
  }
  return -1;
}

void check_meaning(const InstructionMeaning& m) {
  if (colour_index(m.cube) < 0) throw std::invalid_argument("unknown cube colour: " + m.cube);
  if (m.task == InstructionTask::Stack) {
    if (colour_index(m.base) < 0) throw std::invalid_argument("unknown base colour: " + m.base);
    if (m.base == m.cube) throw std::invalid_argument("cannot stack a cube on itself: " + m.cube);
  } else if (!m.base.empty()) {
    throw std::invalid_argument("only Stack has a base cube");
  }
}

std::string join_nonempty(std::initializer_list<const char*> words) {
  std::string out;
  for (const char* w : words) {
    if (*w == '\0') continue;
    if (!out.empty()) out += ' ';
    out += w;
  }
  return out;
}

struct Choice {
  const StructureEntry* structure;
  const VerbEntry* verb;
  const char* noun;
  const char* base_noun;  // "" when elided or for Lift/Roll
  const char* adverb;     // nullptr when none
  ColourWord cube;
  ColourWord base;  // Stack only
};

std::string render(const Choice& c, bool stack) {
  const std::string object = "the " + c.cube.word + " " + c.noun;
  std::string base_phrase;
  if (stack) {
    base_phrase = "the " + c.base.word;
    if (*c.base_noun != '\0') base_phrase += std::string(" ") + c.base_noun;
  }
  auto verb_phrase = [&](const std::string& obj) {
    std::string vp = c.verb->head;
    if (*c.verb->particle == '\0') {
      vp += " " + obj;
    } else if (obj == "it") {
      vp += " it " + std::string(c.verb->particle);
    } else {
      vp += " " + std::string(c.verb->particle) + " " + obj;
    }
    if (*c.verb->prep != '\0') vp += " " + std::string(c.verb->prep) + " " + base_phrase;
    return vp;
  };

  const StructureEntry& s = *c.structure;
  std::string core = s.shape == Shape::TakeAnd
                         ? std::string(s.prefix) + " " + object + " and " + verb_phrase("it")
                         : verb_phrase(object);
  if (c.adverb != nullptr && s.adverb == AdverbSlot::End) core += " " + std::string(c.adverb);

  std::string text;
  if (c.adverb != nullptr && s.adverb == AdverbSlot::Front) {
    text = std::string(c.adverb) + " " + core;
  } else if (s.shape == Shape::Plain && *s.prefix != '\0') {
    text = std::string(s.prefix) + " " + core;
  } else {
    text = core;
  }
  text += s.suffix;
  text[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(text[0])));
  return text;
}

Paraphrase make(const Choice& c, const InstructionMeaning& m, ParaphraseSplit split) {
  const bool stack = m.task == InstructionTask::Stack;
  Paraphrase p;
  p.text = render(c, stack);
  p.meaning = m;
  p.split = split;
  ParaphraseDerivation& d = p.derivation;
  d.verb = join_nonempty({c.verb->head, c.verb->particle, c.verb->prep});
  d.verb_task = c.verb->task;
  d.noun = c.noun;
  d.base_noun = c.base_noun;
  d.colours.push_back(c.cube);
  if (stack) d.colours.push_back(c.base);
  d.adverb = c.adverb != nullptr ? c.adverb : "";
  d.structure = c.structure->id;
  return p;
}

// The synonym variant of a bare imperative; `nth` counts the variants emitted so far, so the
// synonyms (and, for Stack, the colour swapped) take turns.
Choice with_synonym(Choice c, const InstructionMeaning& m, int nth) {
  if (m.task == InstructionTask::Stack) {
    const bool swap_base = nth % 2 == 1;
    const int which = (nth / 2) % 2;
    ColourWord& cw = swap_base ? c.base : c.cube;
    cw.word = kColours[colour_index(cw.colour)].synonyms[which];
  } else {
    c.cube.word = kColours[colour_index(m.cube)].synonyms[nth % 2];
  }
  return c;
}

}  // namespace

const char* task_name(InstructionTask task) {
  switch (task) {
    case InstructionTask::Lift:
      return "lift";
    case InstructionTask::Roll:
      return "roll";
    case InstructionTask::Stack:
      return "stack";
  }
  return "unknown";
}

bool operator==(const InstructionMeaning& a, const InstructionMeaning& b) {
  return a.task == b.task && a.cube == b.cube && a.base == b.base;
}

bool operator!=(const InstructionMeaning& a, const InstructionMeaning& b) {
  return !(a == b);
}

std::vector<InstructionMeaning> all_meanings() {
  std::vector<InstructionMeaning> out;
  for (InstructionTask task : {InstructionTask::Lift, InstructionTask::Roll}) {
    for (const ColourEntry& c : kColours) out.push_back({task, c.name, ""});
  }
  for (const ColourEntry& cube : kColours) {
    for (const ColourEntry& base : kColours) {
      if (std::string(cube.name) != base.name) {
        out.push_back({InstructionTask::Stack, cube.name, base.name});
      }
    }
  }
  return out;
}

std::string canonical_instruction(const InstructionMeaning& meaning) {
  check_meaning(meaning);
  switch (meaning.task) {
    case InstructionTask::Lift:
      return "Lift the " + meaning.cube + " cube";
    case InstructionTask::Roll:
      return "Roll the " + meaning.cube + " cube";
    case InstructionTask::Stack:
      return "Stack the " + meaning.cube + " cube to the " + meaning.base;
  }
  throw std::invalid_argument("unknown task");
}

std::vector<VerbForm> verb_forms() {
  std::vector<VerbForm> out;
  for (const VerbEntry& v : kVerbs) out.push_back({v.task, v.head, v.particle, v.prep, v.split});
  return out;
}

std::vector<ColourWord> colour_words() {
  std::vector<ColourWord> out;
  for (const ColourEntry& c : kColours) {
    out.push_back({c.name, c.name});
    for (const char* synonym : c.synonyms) out.push_back({synonym, c.name});
  }
  return out;
}

std::vector<Paraphrase> generate_paraphrases(const InstructionMeaning& meaning,
                                             ParaphraseSplit split) {
  check_meaning(meaning);
  const bool stack = meaning.task == InstructionTask::Stack;
  constexpr int kNumAdverbs = static_cast<int>(std::size(kAdverbs));
  std::vector<Paraphrase> out;
  int synonym_variants = 0;

  for (std::size_t si = 0; si < std::size(kStructures); ++si) {
    const StructureEntry& s = kStructures[si];
    // Adverb option -1 is "no adverb".
    const int first_adverb = s.adverb == AdverbSlot::Front ? 0 : -1;
    const int last_adverb = s.adverb == AdverbSlot::None ? -1 : kNumAdverbs - 1;
    int vi = -1;  // index among the task's verbs, for the base rotation
    for (const VerbEntry& v : kVerbs) {
      if (v.task != meaning.task) continue;
      ++vi;
      for (std::size_t ni = 0; ni < std::size(kNouns); ++ni) {
        const WordEntry& n = kNouns[ni];
        for (int ai = first_adverb; ai <= last_adverb; ++ai) {
          const bool has_adverb = ai >= 0;
          const int held_out = (s.split == kTest) + (v.split == kTest) + (n.split == kTest) +
                               (has_adverb && kAdverbs[ai].split == kTest);
          if (split == kTrain && held_out != 0) continue;
          if (split == kTest && (held_out != 1 || (has_adverb && kAdverbs[ai].split == kTrain))) {
            continue;
          }

          Choice c;
          c.structure = &s;
          c.verb = &v;
          c.noun = n.word;
          c.base_noun = "";
          if (stack) {
            // ai + 1 counts "no adverb" as 0, so the paper's choice (every index 0) gets the
            // elided base of its wording "to the green".
            const std::size_t r = (static_cast<std::size_t>(vi) + ni + si + (ai + 1)) % 3;
            c.base_noun = r == 0 ? "" : r == 1 ? n.word : kBaseAnaphor;
          }
          c.adverb = has_adverb ? kAdverbs[ai].word : nullptr;
          c.cube = {meaning.cube, meaning.cube};
          if (stack) c.base = {meaning.base, meaning.base};

          out.push_back(make(c, meaning, split));
          if (s.colour_synonyms && !has_adverb) {
            out.push_back(make(with_synonym(c, meaning, synonym_variants++), meaning, split));
          }
        }
      }
    }
  }
  return out;
}

}  // namespace slv
