// Splitting added tokens out of text before BPE, as HF tokenizers' AddedVocabulary does: the
// leftmost match wins, and among the matches at one position the longest.
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace slv::text {

class AddedTokenMatcher {
 public:
  // content must be non-empty and differ from the contents added before.
  void add(std::string content, int id);

  struct Piece {
    std::string_view text;  // the matched token's text, or a non-empty stretch between tokens
    int id;                 // the token's id, or -1 for a stretch to tokenize further
  };
  std::vector<Piece> split(std::string_view text) const;

 private:
  // Candidates by first byte, longest first, so the first hit at a position is the longest.
  std::array<std::vector<std::pair<std::string, int>>, 256> by_first_byte_;
  bool empty_ = true;
};

}  // namespace slv::text
