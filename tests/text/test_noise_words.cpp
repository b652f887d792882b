// Pseudo-words in training sentences: what a word looks like, that each edit is one replacement
// or one insertion that keeps the colours, and the share and determinism of the noisy copies.
#include <gtest/gtest.h>

#include <cctype>
#include <set>
#include <sstream>
#include <stdexcept>

#include "text/noise_words.h"
#include "text/paraphrase.h"

namespace slv {
namespace {

std::vector<std::string> words_of(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

TEST(PseudoWord, IsTwoOrThreeSyllablesOfLowercaseLetters) {
  std::mt19937_64 rng(1);
  std::set<std::string> seen;
  for (int i = 0; i < 500; ++i) {
    const std::string w = pseudo_word(rng);
    EXPECT_GE(w.size(), 4u) << w;
    EXPECT_LE(w.size(), 9u) << w;
    for (char c : w) EXPECT_TRUE(std::islower(static_cast<unsigned char>(c))) << w;
    EXPECT_NE(std::string("aeiou").find(w[1]), std::string::npos) << w << ": consonant, vowel";
    seen.insert(w);
  }
  EXPECT_GT(seen.size(), 450u) << "made-up words rarely repeat";
}

TEST(WithPseudoWords, ReplacesOneWordOrInsertsOneOrTwoAndKeepsTheColours) {
  const std::string sentence = "Could you put the crimson block on the green one?";
  const std::vector<std::string> before = words_of(sentence);
  std::mt19937_64 rng(7);
  int replaced = 0, inserted = 0;
  for (int i = 0; i < 400; ++i) {
    const std::string edited = with_pseudo_words(sentence, rng);
    const std::vector<std::string> after = words_of(edited);
    ASSERT_NE(edited, sentence);
    EXPECT_NE(edited.find("crimson"), std::string::npos) << edited;
    EXPECT_NE(edited.find("green"), std::string::npos) << edited;
    EXPECT_EQ(edited.back(), '?') << edited << ": the sentence still ends as it did";
    EXPECT_TRUE(std::isupper(static_cast<unsigned char>(edited[0]))) << edited;
    if (after.size() == before.size()) {
      ++replaced;
      int differing = 0;
      for (size_t k = 0; k < after.size(); ++k) differing += after[k] != before[k];
      EXPECT_EQ(differing, 1) << edited;
    } else {
      ++inserted;
      ASSERT_GE(after.size(), before.size() + 1) << edited;
      ASSERT_LE(after.size(), before.size() + 2) << edited;
      // Taking the inserted words out gives the sentence back, up to the first word's capital.
      std::string lower_sentence = sentence, lower_edited = edited;
      for (char& c : lower_sentence) c = char(std::tolower(static_cast<unsigned char>(c)));
      for (char& c : lower_edited) c = char(std::tolower(static_cast<unsigned char>(c)));
      size_t k = 0;
      for (char c : lower_sentence) {
        k = lower_edited.find(c, k);
        ASSERT_NE(k, std::string::npos) << edited << " lost a letter of " << sentence;
        ++k;
      }
    }
  }
  EXPECT_GT(replaced, 150);
  EXPECT_GT(inserted, 150);
}

TEST(WithPseudoWords, NeverReplacesAColourWord) {
  std::mt19937_64 rng(3);
  for (int i = 0; i < 200; ++i) {
    const std::string edited = with_pseudo_words("red blue, green?", rng);
    EXPECT_NE(edited.find("red"), std::string::npos) << edited;
    EXPECT_NE(edited.find("blue,"), std::string::npos) << edited;
    EXPECT_NE(edited.find("green"), std::string::npos) << edited;
    EXPECT_GT(words_of(edited).size(), 3u) << "only insertions are left: " << edited;
  }
  EXPECT_THROW(with_pseudo_words("  ", rng), std::invalid_argument);
}

TEST(WithNoisyCopies, AddsCopiesInTurnToMakeTheShareAndRepeatsWithTheSeed) {
  const std::vector<std::string> sentences = {"Lift the red cube", "Roll the blue box",
                                              "Stack the red cube to the green", "Raise it"};
  EXPECT_EQ(with_noisy_copies(sentences, 0, 5), sentences);
  const std::vector<std::string> half = with_noisy_copies(sentences, 0.5, 5);
  ASSERT_EQ(half.size(), 8u);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(half[i], sentences[i]);
    EXPECT_NE(half[4 + i], sentences[i]);
  }
  // The first copy comes from the first sentence: its colour stays.
  EXPECT_NE(half[4].find("red"), std::string::npos) << half[4];
  EXPECT_EQ(with_noisy_copies(sentences, 0.5, 5), half);
  EXPECT_NE(with_noisy_copies(sentences, 0.5, 6), half);
  EXPECT_EQ(with_noisy_copies(sentences, 0.2, 5).size(), 5u);  // one copy is a fifth of five
  EXPECT_THROW(with_noisy_copies(sentences, 0.95, 5), std::invalid_argument);
  EXPECT_THROW(with_noisy_copies(sentences, -0.1, 5), std::invalid_argument);
  EXPECT_THROW(with_noisy_copies({}, 0.5, 5), std::invalid_argument);
}

}  // namespace
}  // namespace slv
