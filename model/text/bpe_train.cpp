// Tokenizer::train: byte-level BPE training over pre-tokenized words, as HF's BpeTrainer does it
// for a ByteLevel tokenizer (without its frequency threshold or alphabet limit).
#include <algorithm>
#include <array>
#include <map>
#include <numeric>
#include <set>
#include <tuple>
#include <unordered_map>
#include <vector>

#include "text/pretokenize.h"
#include "text/tokenizer.h"
#include "text/unicode.h"

namespace slv {
namespace {

[[noreturn]] void fail(const std::string& message) {
  throw TokenizerError("train: " + message);
}

uint64_t pair_key(int left, int right) {
  return static_cast<uint64_t>(left) << 32 | static_cast<uint32_t>(right);
}
int left_of(uint64_t key) {
  return static_cast<int>(key >> 32);
}
int right_of(uint64_t key) {
  return static_cast<int>(key & 0xFFFFFFFF);
}

struct Word {
  std::vector<int> symbols;
  int64_t count;
};

// The training state: symbols by index, the words spelled in them, and the count of every
// adjacent pair with the words it occurs in (a superset: stale entries are harmless).
class Trainer {
 public:
  explicit Trainer(const std::map<std::string, int64_t>& word_counts) {
    std::array<int, 256> bytes;
    std::iota(bytes.begin(), bytes.end(), 0);
    std::sort(bytes.begin(), bytes.end(),
              [](int a, int b) { return text::byte_to_symbol(a) < text::byte_to_symbol(b); });
    std::array<int, 256> symbol_of_byte;
    for (int byte : bytes) {
      symbol_of_byte[byte] = intern(text::to_byte_level(std::string(1, static_cast<char>(byte))));
    }
    for (const auto& [word, count] : word_counts) {
      Word w{{}, count};
      for (char c : word) w.symbols.push_back(symbol_of_byte[static_cast<uint8_t>(c)]);
      words_.push_back(std::move(w));
      count_pairs(static_cast<int>(words_.size()) - 1, +1);
    }
  }

  // Merges the most frequent pair; false when no pair occurs twice.
  bool merge_best() {
    uint64_t best = 0;
    int64_t best_count = 0;
    for (const auto& [key, count] : pair_counts_) {
      if (count > best_count || (count == best_count && spelled_before(key, best))) {
        best = key, best_count = count;
      }
    }
    if (best_count < 2) return false;
    const int a = left_of(best), b = right_of(best);
    const int merged = intern(spellings_[a] + spellings_[b]);
    merges_.emplace_back(spellings_[a], spellings_[b]);
    const std::set<int> affected = std::move(where_[best]);
    where_.erase(best);
    for (int w : affected) {
      count_pairs(w, -1);
      std::vector<int>& s = words_[w].symbols;
      std::vector<int> out;
      for (size_t i = 0; i < s.size(); ++i) {
        const bool hit = i + 1 < s.size() && s[i] == a && s[i + 1] == b;
        out.push_back(hit ? merged : s[i]);
        i += hit;
      }
      s = std::move(out);
      count_pairs(w, +1);
    }
    return true;
  }

  int num_symbols() const { return static_cast<int>(spellings_.size()); }
  const std::vector<std::string>& spellings() const { return spellings_; }
  const std::vector<std::pair<std::string, std::string>>& merges() const { return merges_; }

 private:
  // The index of a spelling, new or (when two merge paths spell the same token) existing.
  int intern(const std::string& spelling) {
    const auto [it, fresh] = index_.emplace(spelling, num_symbols());
    if (fresh) spellings_.push_back(spelling);
    return it->second;
  }

  bool spelled_before(uint64_t x, uint64_t y) const {
    return std::tie(spellings_[left_of(x)], spellings_[right_of(x)]) <
           std::tie(spellings_[left_of(y)], spellings_[right_of(y)]);
  }

  void count_pairs(int w, int sign) {
    const Word& word = words_[w];
    for (size_t i = 0; i + 1 < word.symbols.size(); ++i) {
      const uint64_t key = pair_key(word.symbols[i], word.symbols[i + 1]);
      if ((pair_counts_[key] += sign * word.count) == 0) pair_counts_.erase(key);
      if (sign > 0) where_[key].insert(w);
    }
  }

  std::vector<std::string> spellings_;
  std::unordered_map<std::string, int> index_;
  std::vector<Word> words_;
  std::unordered_map<uint64_t, int64_t> pair_counts_;
  std::unordered_map<uint64_t, std::set<int>> where_;
  std::vector<std::pair<std::string, std::string>> merges_;
};

}  // namespace

// Finding the best pair scans all pairs, O(pairs) per merge: fine for corpora of instructions and
// vocabularies of a few thousand tokens, which is what the project trains.
Tokenizer Tokenizer::train(const std::vector<std::string>& corpus, int vocab_size,
                           const std::vector<std::string>& special_tokens) {
  const int k = static_cast<int>(special_tokens.size());
  if (vocab_size < k + 256) {
    fail("vocab_size " + std::to_string(vocab_size) + " leaves no room for the 256 byte symbols" +
         " and " + std::to_string(k) + " special tokens");
  }
  text::AddedTokenMatcher specials;
  std::vector<AddedToken> added;
  for (int i = 0; i < k; ++i) {
    const std::string& s = special_tokens[i];
    const std::string name = "special token " + std::to_string(i);
    if (s.empty()) fail(name + " is empty");
    if (!text::is_valid_utf8(s)) fail(name + " is not valid UTF-8");
    for (const AddedToken& a : added) {
      if (a.content == s) fail(name + " repeats special token " + std::to_string(a.id));
    }
    specials.add(s, i);
    added.push_back({i, s, true, false});
  }

  std::map<std::string, int64_t> word_counts;  // ordered, so symbol ids do not depend on hashing
  for (const std::string& line : corpus) {
    for (const auto& piece : specials.split(line)) {
      if (piece.id >= 0) continue;
      for (std::string_view word : text::split_gpt2(piece.text)) ++word_counts[std::string(word)];
    }
  }
  Trainer trainer(word_counts);
  while (k + trainer.num_symbols() < vocab_size && trainer.merge_best()) {
  }

  std::vector<std::pair<std::string, int>> vocab;
  for (int i = 0; i < trainer.num_symbols(); ++i) vocab.emplace_back(trainer.spellings()[i], k + i);
  return build(false, std::move(vocab), trainer.merges(), std::move(added));
}

}  // namespace slv
