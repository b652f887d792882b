// Pseudo-words in training sentences, so that a word the language model has never seen stops
// deciding how the error regression reads an instruction.
//
// Why: a language model trained on the training paraphrases alone gives a word it has never seen
// ("cautiously", "brick", "Can you ...?") 5-10 nats per token, and how much depends on the SLV in
// ways no training signal shaped. The regression's gradient then comes mostly from that word,
// and where it happens to cost least decides the task (docs/tuning.md). Trained with made-up
// words in random places, the model learns that such a word says nothing about the SLV, so the
// words it knows (the verb, the colours) lead. This is word dropout by substitution; the made-up
// words are drawn from letters, not from any word list, so no held-out wording enters training.
#pragma once

#include <cstdint>
#include <random>
#include <string>
#include <vector>

namespace slv {

// A pronounceable run of lowercase letters: two or three syllables, each a consonant and a vowel
// with sometimes a closing consonant ("tabomek"). It is an English word only by chance.
std::string pseudo_word(std::mt19937_64& rng);

// One edit of `sentence`, either kind as likely:
//  * a pseudo-word replaces a word that is not a colour word (colour_words() in paraphrase.h),
//    keeping its trailing punctuation and its capital;
//  * one or two pseudo-words go into a gap between words or at either end (at the front they
//    take the capital, and the old first word loses it unless it is "I").
// Throws std::invalid_argument for a sentence without words.
std::string with_pseudo_words(const std::string& sentence, std::mt19937_64& rng);

// `sentences`, then copies of them in turn (the first, the second, ...) each edited by
// with_pseudo_words, as many as make `share` of the result. share = 0 returns the sentences as
// they are; throws std::invalid_argument for a share outside [0, 0.9] or no sentences.
std::vector<std::string> with_noisy_copies(const std::vector<std::string>& sentences, double share,
                                           uint64_t seed);

}  // namespace slv
