// The Unicode pieces the byte-level BPE tokenizer needs: lossless UTF-8 iteration, the character
// classes of the GPT-2 split pattern, and a partial NFC.
//
// Exactness:
// * UTF-8 decoding is exact (RFC 3629: overlong forms, surrogates and code points above U+10FFFF
//   are invalid). Every byte that does not start a valid sequence is a character of its own that
//   belongs to no class, so iteration never loses or changes a byte.
// * is_space is exact: the Unicode White_Space property, which is what `\s` means in the GPT-2
//   pattern.
// * is_letter (\p{L}) and is_number (\p{N}) are exact for ASCII and Latin-1. Above U+00FF they use
//   a hand-made table of the major scripts' ranges: Latin Extended, IPA, Greek, Cyrillic,
//   Armenian, Hebrew, Arabic, the Indic scripts, Thai, Lao, Georgian, Hangul, Ethiopic, Khmer,
//   Kana, Bopomofo, CJK ideographs, Yi, fullwidth forms, math alphanumerics. Ranges are whole
//   blocks or large runs of them, so some combining marks and unassigned code points inside those
//   runs count as letters, and letters of scripts outside the table count as "other". Digit runs
//   of the common scripts, super- and subscripts, vulgar fractions, Roman numerals and circled
//   numbers are numbers.
// * nfc is partial: it composes an ASCII base letter directly followed by a combining diacritic
//   (U+0300..U+0328) into the precomposed letter of Latin-1 or Latin Extended-A, which covers the
//   decomposed forms of those two blocks. Canonical reordering of marks, second marks, Hangul
//   jamo, singletons (U+212B ANGSTROM SIGN...) and every other composition are left as they are.
//   ASCII and text that is already composed pass through unchanged, as in full NFC.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace slv::text {

// A code point above U+10FFFF stands for an invalid byte; it is in none of the classes.
constexpr char32_t kInvalidChar = 0x110000;

struct Utf8Char {
  char32_t code_point;  // kInvalidChar for an invalid byte
  size_t length;        // bytes consumed: 1..4 (1 for an invalid byte)
};

// The character starting at text[pos] (pos < text.size()).
Utf8Char next_char(std::string_view text, size_t pos);

// UTF-8 encoding of a valid code point.
std::string encode_utf8(char32_t code_point);

bool is_letter(char32_t c);
bool is_number(char32_t c);
bool is_space(char32_t c);

// True when text is well-formed UTF-8.
bool is_valid_utf8(std::string_view text);

// The partial NFC described above. Invalid bytes are copied unchanged.
std::string nfc(std::string_view text);

}  // namespace slv::text
