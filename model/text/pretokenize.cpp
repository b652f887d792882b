#include "text/pretokenize.h"

#include <algorithm>
#include <iterator>

#include "text/unicode.h"

namespace slv::text {
namespace {

enum class CharClass { kLetter, kNumber, kSpace, kOther };

CharClass classify(char32_t c) {
  if (is_letter(c)) return CharClass::kLetter;
  if (is_number(c)) return CharClass::kNumber;
  if (is_space(c)) return CharClass::kSpace;
  return CharClass::kOther;  // includes invalid bytes
}

CharClass class_at(std::string_view text, size_t pos) {
  return classify(next_char(text, pos).code_point);
}

// End of the run of characters of class c that starts at pos.
size_t run_end(std::string_view text, size_t pos, CharClass c) {
  while (pos < text.size()) {
    const Utf8Char ch = next_char(text, pos);
    if (classify(ch.code_point) != c) break;
    pos += ch.length;
  }
  return pos;
}

// Length of the pattern's match at pos (always at least one byte): the alternatives in order.
size_t match_at(std::string_view text, size_t pos) {
  const std::string_view rest = text.substr(pos);
  if (rest[0] == '\'') {
    for (std::string_view suffix : {"s", "t", "re", "ve", "m", "ll", "d"}) {
      if (rest.substr(1, suffix.size()) == suffix) return 1 + suffix.size();
    }
  }
  // ` ?\p{L}+`, ` ?\p{N}+`, ` ?[^\s\p{L}\p{N}]+`: one ASCII space may lead a run of one class.
  const size_t start = (rest[0] == ' ' && rest.size() > 1) ? pos + 1 : pos;
  const CharClass c = class_at(text, start);
  if (c != CharClass::kSpace) return run_end(text, start, c) - pos;
  // `\s+(?!\S)`: the whitespace run, less its last character when a non-space follows, so that
  // character can lead the next word; `\s+` when that leaves nothing.
  size_t end = pos, last = pos;
  while (end < text.size()) {
    const Utf8Char ch = next_char(text, end);
    if (!is_space(ch.code_point)) break;
    last = end;
    end += ch.length;
  }
  if (end < text.size() && last > pos) return last - pos;
  return end - pos;
}

// Symbols run from '!' to U+0143, the last of the 68 shifted bytes.
constexpr char32_t kAlphabetEnd = 0x100 + 68;

struct Alphabet {
  char32_t symbol[256];    // by byte
  int byte[kAlphabetEnd];  // by symbol, -1 outside the alphabet
};

const Alphabet& alphabet() {
  static const Alphabet table = [] {
    Alphabet a;
    std::fill(std::begin(a.byte), std::end(a.byte), -1);
    char32_t shifted = 0x100;
    for (int b = 0; b < 256; ++b) {
      const bool printable = (b >= '!' && b <= '~') || (b >= 0xA1 && b <= 0xAC) || b >= 0xAE;
      a.symbol[b] = printable ? static_cast<char32_t>(b) : shifted++;
      a.byte[a.symbol[b]] = b;
    }
    return a;
  }();
  return table;
}

}  // namespace

std::vector<std::string_view> split_gpt2(std::string_view text) {
  std::vector<std::string_view> words;
  for (size_t pos = 0; pos < text.size();) {
    const size_t length = match_at(text, pos);
    words.push_back(text.substr(pos, length));
    pos += length;
  }
  return words;
}

char32_t byte_to_symbol(uint8_t byte) {
  return alphabet().symbol[byte];
}

int symbol_to_byte(char32_t symbol) {
  return symbol < kAlphabetEnd ? alphabet().byte[symbol] : -1;
}

std::string to_byte_level(std::string_view bytes) {
  std::string out;
  for (char b : bytes) out += encode_utf8(byte_to_symbol(static_cast<uint8_t>(b)));
  return out;
}

std::string from_byte_level(std::string_view token) {
  std::string out;
  for (size_t pos = 0; pos < token.size();) {
    const Utf8Char ch = next_char(token, pos);
    const int byte = ch.code_point == kInvalidChar ? -1 : symbol_to_byte(ch.code_point);
    // As HF's ByteLevel decoder: a token with any character outside the alphabet is its own UTF-8.
    if (byte < 0) return std::string(token);
    out += static_cast<char>(byte);
    pos += ch.length;
  }
  return out;
}

}  // namespace slv::text
