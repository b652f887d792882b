#include "text/noise_words.h"

#include <cctype>
#include <cmath>
#include <cstring>
#include <set>
#include <sstream>
#include <stdexcept>

#include "text/paraphrase.h"

namespace slv {
namespace {

constexpr char kConsonants[] = "bcdfghjklmnprstvwz";
constexpr char kVowels[] = "aeiou";
constexpr char kPunctuation[] = ",.?!";

int uniform(std::mt19937_64& rng, int lo, int hi) {
  return std::uniform_int_distribution<int>(lo, hi)(rng);
}

char pick(const char* letters, size_t count, std::mt19937_64& rng) {
  return letters[size_t(uniform(rng, 0, int(count) - 1))];
}

std::vector<std::string> split_words(const std::string& sentence) {
  std::istringstream in(sentence);
  std::vector<std::string> words;
  for (std::string w; in >> w;) words.push_back(w);
  return words;
}

// The word without its trailing punctuation, lowercased: "Green?" -> "green".
std::string bare(const std::string& word) {
  std::string out;
  for (char c : word)
    if (!std::strchr(kPunctuation, c)) out += char(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

bool is_colour_word(const std::string& word) {
  static const std::set<std::string> colours = [] {
    std::set<std::string> s;
    for (const ColourWord& c : colour_words()) s.insert(c.word);
    return s;
  }();
  return colours.count(bare(word)) > 0;
}

bool capitalised(const std::string& word) {
  return !word.empty() && std::isupper(static_cast<unsigned char>(word[0]));
}

std::string with_capital(std::string word, bool capital) {
  if (!word.empty() && word != "I")
    word[0] = char(capital ? std::toupper(static_cast<unsigned char>(word[0]))
                           : std::tolower(static_cast<unsigned char>(word[0])));
  return word;
}

}  // namespace

std::string pseudo_word(std::mt19937_64& rng) {
  std::string word;
  for (int syllables = uniform(rng, 2, 3); syllables > 0; --syllables) {
    word += pick(kConsonants, sizeof kConsonants - 1, rng);
    word += pick(kVowels, sizeof kVowels - 1, rng);
    if (uniform(rng, 0, 9) < 3) word += pick(kConsonants, sizeof kConsonants - 1, rng);
  }
  return word;
}

std::string with_pseudo_words(const std::string& sentence, std::mt19937_64& rng) {
  std::vector<std::string> words = split_words(sentence);
  if (words.empty()) throw std::invalid_argument("a sentence without words");
  std::vector<size_t> replaceable;
  for (size_t i = 0; i < words.size(); ++i)
    if (!is_colour_word(words[i])) replaceable.push_back(i);
  const bool replace = !replaceable.empty() && uniform(rng, 0, 1) == 0;
  if (replace) {
    std::string& w = words[replaceable[size_t(uniform(rng, 0, int(replaceable.size()) - 1))]];
    const size_t end = w.find_first_of(kPunctuation);
    w = with_capital(pseudo_word(rng), capitalised(w)) +
        (end == std::string::npos ? "" : w.substr(end));
  } else {
    const size_t gap = size_t(uniform(rng, 0, int(words.size())));
    std::vector<std::string> inserted;
    for (int n = uniform(rng, 1, 2); n > 0; --n) inserted.push_back(pseudo_word(rng));
    if (gap == 0) {
      words[0] = with_capital(words[0], false);
      inserted[0] = with_capital(inserted[0], true);
    } else if (gap == words.size()) {
      // After the last word: its punctuation ends the sentence still ("..., please" stays last).
      std::string& last = words.back();
      const size_t end = last.find_first_of(kPunctuation);
      if (end != std::string::npos) {
        inserted.back() += last.substr(end);
        last.erase(end);
      }
    }
    words.insert(words.begin() + std::ptrdiff_t(gap), inserted.begin(), inserted.end());
  }
  std::string out;
  for (const std::string& w : words) out += (out.empty() ? "" : " ") + w;
  return out;
}

std::vector<std::string> with_noisy_copies(const std::vector<std::string>& sentences, double share,
                                           uint64_t seed) {
  if (!(share >= 0 && share <= 0.9))
    throw std::invalid_argument("the share of noisy copies must lie in [0, 0.9]");
  if (sentences.empty()) throw std::invalid_argument("no sentences to copy");
  const size_t copies = size_t(std::lround(double(sentences.size()) * share / (1 - share)));
  std::mt19937_64 rng(seed);
  std::vector<std::string> out = sentences;
  for (size_t k = 0; k < copies; ++k)
    out.push_back(with_pseudo_words(sentences[k % sentences.size()], rng));
  return out;
}

}  // namespace slv
