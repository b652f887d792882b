// The ByteLevel pre-tokenizer of GPT-2 / GPT-NeoX: the GPT-2 split pattern and the byte <-> symbol
// alphabet (bytes_to_unicode) that lets every byte string be spelled as a printable token.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace slv::text {

// Splits text as the GPT-2 pattern does, by hand since std::regex has no \p{L}:
//   's|'t|'re|'ve|'m|'ll|'d| ?\p{L}+| ?\p{N}+| ?[^\s\p{L}\p{N}]+|\s+(?!\S)|\s+
// with the character classes of unicode.h. The pieces cover the text exactly, in order.
std::vector<std::string_view> split_gpt2(std::string_view text);

// bytes_to_unicode: the printable bytes '!'..'~', '¡'..'¬', '®'..'ÿ' stand for themselves, the
// other 68 bytes for U+0100 + n in increasing byte order (' ' -> 'Ġ' U+0120, '\n' -> 'Ċ').
char32_t byte_to_symbol(uint8_t byte);
// The byte a symbol stands for, or -1 for a character outside the alphabet.
int symbol_to_byte(char32_t symbol);

// The token spelling of a byte string, and back. A token with a character outside the alphabet
// (possible in a loaded vocabulary) decodes to its own UTF-8, so decoding never drops a byte.
std::string to_byte_level(std::string_view bytes);
std::string from_byte_level(std::string_view token);

}  // namespace slv::text
