// The expectations below restate the split and the vocabulary of the header's table on their own,
// so that a change to the grammar tables that breaks the documented split fails here.
#include <gtest/gtest.h>

#include <cctype>
#include <cstdio>
#include <map>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "text/paraphrase.h"

namespace slv {
namespace {

using Split = ParaphraseSplit;

const std::set<std::string> kHeldOutVerbs = {
    "elevate", "heave up", "flip over", "overturn", "set on", "balance on top of", "pile onto"};
const std::set<std::string> kHeldOutNouns = {"brick", "piece"};
const std::set<std::string> kHeldOutAdverbs = {"cautiously", "steadily"};
const std::set<std::string> kHeldOutStructures = {"can_you", "like_you_to", "go_ahead_and",
                                                  "grab_and"};
// The words that make a held-out entry recognisable in text: verb heads, nouns, adverbs, and the
// words only held-out structures use.
const std::set<std::string> kHeldOutWords = {
    "elevate",    "heave",    "flip", "overturn", "set",  "balance", "pile",  "brick", "piece",
    "cautiously", "steadily", "can",  "would",    "like", "go",      "ahead", "grab"};

// Verb words per task, kept apart from the generator's tables.
const std::map<InstructionTask, std::set<std::string>> kTaskVerbWords = {
    {InstructionTask::Lift, {"lift", "pick", "raise", "hoist", "elevate", "heave"}},
    {InstructionTask::Roll, {"roll", "tip", "topple", "turn", "flip", "overturn"}},
    {InstructionTask::Stack, {"stack", "put", "place", "set", "balance", "pile"}},
};

const std::map<std::string, std::set<std::string>> kColourWords = {
    {"red", {"red", "crimson", "scarlet"}},
    {"green", {"green", "lime", "emerald"}},
    {"blue", {"blue", "navy", "cobalt"}},
};

// Capitalised, as in the golden sentences.
const char* task_label(InstructionTask t) {
  switch (t) {
    case InstructionTask::Lift:
      return "Lift";
    case InstructionTask::Roll:
      return "Roll";
    case InstructionTask::Stack:
      return "Stack";
  }
  return "?";
}

std::string describe(const InstructionMeaning& m) {
  return std::string(task_label(m.task)) + " " + m.cube + (m.base.empty() ? "" : " on " + m.base);
}

// Lower-case words, split at everything but letters.
std::vector<std::string> words(const std::string& text) {
  std::vector<std::string> out;
  std::string w;
  for (char ch : text + " ") {
    if (std::isalpha(static_cast<unsigned char>(ch))) {
      w += static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    } else if (!w.empty()) {
      out.push_back(w);
      w.clear();
    }
  }
  return out;
}

std::vector<Paraphrase> all_of(Split split) {
  std::vector<Paraphrase> out;
  for (const InstructionMeaning& m : all_meanings()) {
    for (Paraphrase& p : generate_paraphrases(m, split)) out.push_back(std::move(p));
  }
  return out;
}

std::string serialise(const Paraphrase& p) {
  const ParaphraseDerivation& d = p.derivation;
  std::string s = p.text + "|" + describe(p.meaning) + "|" + (p.split == Split::Train ? "T" : "E") +
                  "|" + d.verb + "|" + task_label(d.verb_task) + "|" + d.noun + "|" + d.base_noun +
                  "|" + d.adverb + "|" + d.structure;
  for (const ColourWord& c : d.colours) s += "|" + c.word + "=" + c.colour;
  return s;
}

int held_out_entries(const ParaphraseDerivation& d) {
  return static_cast<int>(kHeldOutVerbs.count(d.verb) + kHeldOutNouns.count(d.noun) +
                          kHeldOutAdverbs.count(d.adverb) + kHeldOutStructures.count(d.structure));
}

TEST(Paraphrase, AllMeaningsAreThreeLiftThreeRollAndSixOrderedStackPairs) {
  const std::vector<InstructionMeaning> meanings = all_meanings();
  ASSERT_EQ(meanings.size(), 12u);
  std::set<std::string> seen;
  std::map<InstructionTask, int> per_task;
  for (const InstructionMeaning& m : meanings) {
    EXPECT_TRUE(seen.insert(describe(m)).second) << describe(m);
    ++per_task[m.task];
    EXPECT_EQ(kColourWords.count(m.cube), 1u) << describe(m);
    if (m.task == InstructionTask::Stack) {
      EXPECT_EQ(kColourWords.count(m.base), 1u) << describe(m);
      EXPECT_NE(m.cube, m.base);
    } else {
      EXPECT_TRUE(m.base.empty()) << describe(m);
    }
  }
  EXPECT_EQ(per_task[InstructionTask::Lift], 3);
  EXPECT_EQ(per_task[InstructionTask::Roll], 3);
  EXPECT_EQ(per_task[InstructionTask::Stack], 6);
}

TEST(Paraphrase, CanonicalInstructionIsThePapersWordingAndTheFirstTrainSentence) {
  const std::set<std::string> expected = {"Lift the red cube",
                                          "Lift the green cube",
                                          "Lift the blue cube",
                                          "Roll the red cube",
                                          "Roll the green cube",
                                          "Roll the blue cube",
                                          "Stack the red cube to the green",
                                          "Stack the red cube to the blue",
                                          "Stack the green cube to the red",
                                          "Stack the green cube to the blue",
                                          "Stack the blue cube to the red",
                                          "Stack the blue cube to the green"};
  std::set<std::string> got;
  for (const InstructionMeaning& m : all_meanings()) {
    const std::string canonical = canonical_instruction(m);
    got.insert(canonical);
    const std::vector<Paraphrase> train = generate_paraphrases(m, Split::Train);
    ASSERT_FALSE(train.empty());
    EXPECT_EQ(train.front().text, canonical);
    for (const Paraphrase& p : generate_paraphrases(m, Split::Test)) EXPECT_NE(p.text, canonical);
  }
  EXPECT_EQ(got, expected);
  EXPECT_EQ(canonical_instruction({InstructionTask::Stack, "red", "green"}),
            "Stack the red cube to the green");
  EXPECT_EQ(canonical_instruction({InstructionTask::Roll, "blue", ""}), "Roll the blue cube");
}

TEST(Paraphrase, HeldOutWordsOccurInNoTrainSentence) {
  for (const Paraphrase& p : all_of(Split::Train)) {
    for (const std::string& w : words(p.text)) {
      EXPECT_EQ(kHeldOutWords.count(w), 0u) << "'" << w << "' in Train: " << p.text;
    }
  }
}

TEST(Paraphrase, TrainDerivationsUseOnlyTrainEntries) {
  for (const Paraphrase& p : all_of(Split::Train)) {
    EXPECT_EQ(p.split, Split::Train);
    EXPECT_EQ(held_out_entries(p.derivation), 0) << p.text;
  }
}

TEST(Paraphrase, EveryTestSentenceHoldsOutExactlyOneEntry) {
  for (const Paraphrase& p : all_of(Split::Test)) {
    EXPECT_EQ(p.split, Split::Test);
    EXPECT_EQ(held_out_entries(p.derivation), 1) << p.text;
    // And the text shows it: a held-out verb head, noun, adverb or structure word.
    int held_out_words = 0;
    for (const std::string& w : words(p.text)) held_out_words += kHeldOutWords.count(w) ? 1 : 0;
    EXPECT_GE(held_out_words, 1) << p.text;
  }
}

TEST(Paraphrase, EveryHeldOutEntryAndWordIsUsedBySomeTestSentence) {
  std::set<std::string> verbs, nouns, adverbs, structures, used_words;
  for (const Paraphrase& p : all_of(Split::Test)) {
    verbs.insert(p.derivation.verb);
    nouns.insert(p.derivation.noun);
    adverbs.insert(p.derivation.adverb);
    structures.insert(p.derivation.structure);
    for (const std::string& w : words(p.text)) used_words.insert(w);
  }
  for (const std::string& v : kHeldOutVerbs) EXPECT_EQ(verbs.count(v), 1u) << v;
  for (const std::string& n : kHeldOutNouns) EXPECT_EQ(nouns.count(n), 1u) << n;
  for (const std::string& a : kHeldOutAdverbs) EXPECT_EQ(adverbs.count(a), 1u) << a;
  for (const std::string& s : kHeldOutStructures) EXPECT_EQ(structures.count(s), 1u) << s;
  for (const std::string& w : kHeldOutWords) EXPECT_EQ(used_words.count(w), 1u) << w;
}

TEST(Paraphrase, DerivationNamesTheMeaningsTaskAndColoursInSentenceOrder) {
  for (Split split : {Split::Train, Split::Test}) {
    for (const InstructionMeaning& m : all_meanings()) {
      for (const Paraphrase& p : generate_paraphrases(m, split)) {
        const ParaphraseDerivation& d = p.derivation;
        EXPECT_EQ(p.meaning, m) << p.text;
        EXPECT_EQ(d.verb_task, m.task) << p.text;
        std::vector<std::string> expected_colours = {m.cube};
        if (m.task == InstructionTask::Stack) expected_colours.push_back(m.base);
        ASSERT_EQ(d.colours.size(), expected_colours.size()) << p.text;

        // The colour words of the text, read independently of the derivation.
        std::vector<std::string> text_colour_words;
        for (const std::string& w : words(p.text)) {
          for (const auto& [colour, synonyms] : kColourWords) {
            if (synonyms.count(w)) text_colour_words.push_back(w);
          }
        }
        ASSERT_EQ(text_colour_words.size(), expected_colours.size()) << p.text;
        for (std::size_t i = 0; i < expected_colours.size(); ++i) {
          EXPECT_EQ(d.colours[i].colour, expected_colours[i]) << p.text;
          EXPECT_EQ(d.colours[i].word, text_colour_words[i]) << p.text;
          EXPECT_EQ(kColourWords.at(expected_colours[i]).count(text_colour_words[i]), 1u) << p.text;
        }
      }
    }
  }
}

TEST(Paraphrase, SentenceNamesAVerbOfItsOwnTaskAndNoneOfTheOthers) {
  for (Split split : {Split::Train, Split::Test}) {
    for (const Paraphrase& p : all_of(split)) {
      int own = 0, other = 0;
      for (const std::string& w : words(p.text)) {
        for (const auto& [task, verbs] : kTaskVerbWords) {
          if (verbs.count(w)) (task == p.meaning.task ? own : other) += 1;
        }
      }
      EXPECT_EQ(own, 1) << p.text;
      EXPECT_EQ(other, 0) << p.text;
    }
  }
}

TEST(Paraphrase, DerivationWordsAppearInTheText) {
  for (Split split : {Split::Train, Split::Test}) {
    for (const Paraphrase& p : all_of(split)) {
      const ParaphraseDerivation& d = p.derivation;
      const std::vector<std::string> ws = words(p.text);
      const std::set<std::string> in_text(ws.begin(), ws.end());
      for (const std::string& w : words(d.verb)) EXPECT_EQ(in_text.count(w), 1u) << p.text;
      EXPECT_EQ(in_text.count(d.noun), 1u) << p.text;
      if (!d.base_noun.empty()) {
        EXPECT_EQ(in_text.count(d.base_noun), 1u) << p.text;
      }
      if (!d.adverb.empty()) {
        EXPECT_EQ(in_text.count(d.adverb), 1u) << p.text;
      }
      if (p.meaning.task != InstructionTask::Stack) {
        EXPECT_TRUE(d.base_noun.empty()) << p.text;
      }
      // Each colour word is followed by the noun the derivation gives it, or, for an elided
      // base, by no noun at all.
      const std::set<std::string> nouns = {"cube", "block", "box", "brick", "piece", "one"};
      std::size_t colours_seen = 0;
      for (std::size_t i = 0; i < ws.size(); ++i) {
        if (colours_seen >= d.colours.size() || ws[i] != d.colours[colours_seen].word) continue;
        const std::string next = i + 1 < ws.size() ? ws[i + 1] : "";
        const std::string& noun = colours_seen == 0 ? d.noun : d.base_noun;
        if (noun.empty()) {
          EXPECT_EQ(nouns.count(next), 0u) << p.text;
        } else {
          EXPECT_EQ(next, noun) << p.text;
        }
        ++colours_seen;
      }
      EXPECT_EQ(colours_seen, d.colours.size()) << p.text;
    }
  }
}

TEST(Paraphrase, NoSentenceIsGeneratedTwiceAcrossMeaningsAndSplits) {
  std::map<std::string, std::string> owner;
  for (Split split : {Split::Train, Split::Test}) {
    for (const Paraphrase& p : all_of(split)) {
      const std::string who = describe(p.meaning) + (split == Split::Train ? " train" : " test");
      const auto [it, inserted] = owner.emplace(p.text, who);
      EXPECT_TRUE(inserted) << p.text << " from " << who << " and " << it->second;
    }
  }
}

TEST(Paraphrase, GenerationIsDeterministic) {
  for (Split split : {Split::Train, Split::Test}) {
    for (const InstructionMeaning& m : all_meanings()) {
      const std::vector<Paraphrase> a = generate_paraphrases(m, split);
      const std::vector<Paraphrase> b = generate_paraphrases(m, split);
      ASSERT_EQ(a.size(), b.size());
      for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(serialise(a[i]), serialise(b[i]));
    }
  }
}

TEST(Paraphrase, SentencesAreCapitalisedSingleSpacedAndOnlyQuestionsArePunctuatedAtTheEnd) {
  for (Split split : {Split::Train, Split::Test}) {
    for (const Paraphrase& p : all_of(split)) {
      const std::string& t = p.text;
      ASSERT_FALSE(t.empty());
      EXPECT_TRUE(std::isupper(static_cast<unsigned char>(t[0]))) << t;
      EXPECT_EQ(t.find("  "), std::string::npos) << t;
      EXPECT_NE(t.back(), ' ') << t;
      EXPECT_NE(t.back(), '.') << t;
      EXPECT_EQ(t.find(" ,"), std::string::npos) << t;
      const std::string first = words(t)[0];
      const bool question = first == "could" || first == "can";
      EXPECT_EQ(t.back() == '?', question) << t;
      EXPECT_EQ(t.find('?'), question ? t.size() - 1 : std::string::npos) << t;
      // Past the first letter only lower case, except the pronoun "I", which only opens a sentence.
      for (std::size_t i = 1; i < t.size(); ++i) {
        const unsigned char ch = static_cast<unsigned char>(t[i]);
        EXPECT_TRUE(std::islower(ch) || ch == ' ' || ch == ',' || ch == '?') << t;
      }
      const std::vector<std::string> ws = words(t);
      for (std::size_t i = 1; i < ws.size(); ++i) EXPECT_NE(ws[i], "i") << t;
      if (ws[0] == "i") {
        EXPECT_EQ(t.rfind("I ", 0), 0u) << t;
      }
      // A comma only in the trailing ", please".
      const std::size_t comma = t.find(',');
      if (comma != std::string::npos) {
        EXPECT_EQ(t.substr(comma), ", please") << t;
      }
    }
  }
}

TEST(Paraphrase, PhrasalParticleFollowsThePronounAndPrecedesANounObject) {
  int after_pronoun = 0, before_noun = 0;
  for (Split split : {Split::Train, Split::Test}) {
    for (const Paraphrase& p : all_of(split)) {
      const std::vector<std::string> ws = words(p.text);
      for (std::size_t i = 1; i < ws.size(); ++i) {
        if (ws[i] != "up" && ws[i] != "over") continue;
        if (ws[i - 1] == "it") {
          ++after_pronoun;
        } else {
          ASSERT_LT(i + 1, ws.size()) << p.text;
          EXPECT_EQ(ws[i + 1], "the") << p.text;
          ++before_noun;
        }
      }
    }
  }
  EXPECT_GT(after_pronoun, 0);
  EXPECT_GT(before_noun, 0);
}

TEST(Paraphrase, CanonicalColourWordIsByFarTheMostFrequentForEachColour) {
  for (Split split : {Split::Train, Split::Test}) {
    std::map<std::string, int> count;
    for (const Paraphrase& p : all_of(split)) {
      for (const std::string& w : words(p.text)) ++count[w];
    }
    for (const auto& [colour, synonyms] : kColourWords) {
      for (const std::string& s : synonyms) {
        if (s == colour) continue;
        EXPECT_GT(count[s], 0) << s;
        EXPECT_GT(count[colour], 5 * count[s]) << colour << " vs " << s;
      }
    }
  }
}

TEST(Paraphrase, StackBaseIsNamedElidedBySameNounAndByOne) {
  std::map<std::string, int> forms;
  for (Split split : {Split::Train, Split::Test}) {
    for (const Paraphrase& p :
         generate_paraphrases({InstructionTask::Stack, "blue", "red"}, split)) {
      const ParaphraseDerivation& d = p.derivation;
      EXPECT_TRUE(d.base_noun.empty() || d.base_noun == d.noun || d.base_noun == "one") << p.text;
      ++forms[d.base_noun.empty() ? "elided" : d.base_noun == "one" ? "one" : "same"];
    }
  }
  EXPECT_GT(forms["elided"], 50);
  EXPECT_GT(forms["same"], 50);
  EXPECT_GT(forms["one"], 50);
}

TEST(Paraphrase, CountsPerTaskAndSplitAreInRange) {
  for (Split split : {Split::Train, Split::Test}) {
    std::map<InstructionTask, std::set<std::size_t>> sizes;
    for (const InstructionMeaning& m : all_meanings()) {
      const std::size_t n = generate_paraphrases(m, split).size();
      sizes[m.task].insert(n);
      if (split == Split::Train) {
        EXPECT_GE(n, 150u) << describe(m);
        EXPECT_LE(n, 600u) << describe(m);
      } else {
        EXPECT_GE(n, 50u) << describe(m);
        EXPECT_LE(n, 300u) << describe(m);
      }
    }
    for (const auto& [task, ns] : sizes) {
      std::printf("[ paraphrases ] %-5s %-5s per meaning: %zu..%zu\n", task_label(task),
                  split == Split::Train ? "Train" : "Test", *ns.begin(), *ns.rbegin());
    }
  }
}

TEST(Paraphrase, MeaningsOutsideTheTwelveAreRejected) {
  EXPECT_THROW(generate_paraphrases({InstructionTask::Lift, "purple", ""}, Split::Train),
               std::invalid_argument);
  EXPECT_THROW(generate_paraphrases({InstructionTask::Lift, "red", "green"}, Split::Train),
               std::invalid_argument);
  EXPECT_THROW(generate_paraphrases({InstructionTask::Stack, "red", "red"}, Split::Test),
               std::invalid_argument);
  EXPECT_THROW(generate_paraphrases({InstructionTask::Stack, "red", ""}, Split::Train),
               std::invalid_argument);
  EXPECT_THROW(canonical_instruction({InstructionTask::Stack, "crimson", "green"}),
               std::invalid_argument);
}

}  // namespace
}  // namespace slv
