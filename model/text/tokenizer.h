// A byte-level BPE tokenizer that reads and writes Hugging Face tokenizers' tokenizer.json for the
// GPT-2 / GPT-NeoX family (GPT-NeoX's 20B_tokenizer.json, used by the RWKV-4 Pile models), and
// trains small vocabularies of the same kind.
//
// encode follows HF's pipeline for this configuration:
//  1. added tokens with normalized=false (the special ones) are split out of the raw text;
//  2. each stretch between them is NFC-normalized when the file has an NFC normalizer (a partial
//     NFC, see text/unicode.h), then the added tokens with normalized=true are split out of it;
//  3. the rest is split into words by the GPT-2 pattern (text/pretokenize.h), each word's bytes
//     are spelled in the byte-level alphabet and merged by BPE, lowest merge rank first.
// Added tokens are matched leftmost-longest. Every byte has a symbol, so encode accepts any byte
// string, invalid UTF-8 included; it throws only if the vocabulary lacks a byte's symbol (HF would
// silently drop that byte). decode emits each token's bytes (an added token's literal content),
// so decode(encode(t)) == t exactly without a normalizer, and with NFC for text that NFC leaves
// unchanged (all ASCII, for one).
//
// Supported tokenizer.json: model BPE without dropout, unk_token, subword prefix or suffix,
// fuse_unk, byte_fallback or ignore_merges; normalizer null or NFC; pre_tokenizer and decoder
// ByteLevel with add_prefix_space false; post_processor null or ByteLevel; truncation and padding
// null; added tokens without lstrip, rstrip or single_word. Anything else is rejected rather than
// encoded differently. Token ids over model.vocab and added_tokens together must be 0..n-1.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "text/added_tokens.h"

namespace slv {

// Every malformed file, bad argument or unencodable input is reported with this type.
class TokenizerError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Tokenizer {
 public:
  static Tokenizer from_json(const std::string& json_text);
  static Tokenizer load(const std::string& path);

  // Byte-level BPE training. Ids: the special tokens 0..k-1 in the order given (added tokens with
  // special=true, normalized=false, not in model.vocab), then the 256 byte symbols in
  // bytes_to_unicode order, then one id per merge in the order learned. Each step merges the
  // adjacent pair with the highest count over the pre-tokenized words (special tokens are split
  // out of the corpus first); ties go to the lexicographically smallest (left, right) spelling.
  // Training stops at vocab_size tokens or when no pair occurs twice. The result has no
  // normalizer, so it round-trips every byte string.
  static Tokenizer train(const std::vector<std::string>& corpus, int vocab_size,
                         const std::vector<std::string>& special_tokens);

  // tokenizer.json with the top-level structure of 20B_tokenizer.json; merges as "a b" strings
  // (as ["a", "b"] pairs only where a symbol contains a space, which the string form cannot hold).
  std::string to_json() const;
  void save(const std::string& path) const;

  std::vector<int> encode(std::string_view text) const;
  std::string decode(const std::vector<int>& ids) const;

  // Model vocabulary and added tokens together.
  int vocab_size() const { return static_cast<int>(tokens_.size()); }
  // The id of an added token's content or, failing that, of a vocabulary spelling ("Ġthe").
  std::optional<int> token_id(std::string_view token) const;
  // An added token's content or the vocabulary spelling.
  std::string token(int id) const;

 private:
  struct AddedToken {
    int id;
    std::string content;
    bool special;
    bool normalized;
  };
  struct Merge {
    int rank;
    int id;  // of the merged token
  };

  // The one constructor: validates everything (messages name tokenizer.json fields).
  static Tokenizer build(bool nfc, std::vector<std::pair<std::string, int>> vocab,
                         const std::vector<std::pair<std::string, std::string>>& merges,
                         std::vector<AddedToken> added);
  void bpe(std::string_view word, std::vector<int>& ids) const;
  void check_id(int id) const;

  bool nfc_ = false;
  std::vector<std::string> tokens_;  // by id: added content or vocabulary spelling
  std::vector<std::string> bytes_;   // by id: what decode emits
  std::vector<bool> in_vocab_;       // by id: listed in model.vocab
  std::unordered_map<std::string, int> vocab_;
  std::vector<std::pair<int, int>> merges_;            // by rank
  std::unordered_map<uint64_t, Merge> merge_of_pair_;  // key: left id << 32 | right id
  std::array<int, 256> byte_ids_{};                    // -1 where the vocabulary lacks the symbol
  std::vector<AddedToken> added_;                      // in file order
  std::unordered_map<std::string, int> added_ids_;
  text::AddedTokenMatcher raw_matcher_, normalized_matcher_;
};

}  // namespace slv
