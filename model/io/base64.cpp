#include "io/base64.h"

namespace slv {
namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

int value_of(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

}  // namespace

std::string base64_encode(const uint8_t* data, size_t size) {
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (size_t i = 0; i < size; i += 3) {
    const uint32_t n = uint32_t(data[i]) << 16 | (i + 1 < size ? uint32_t(data[i + 1]) << 8 : 0) |
                       (i + 2 < size ? data[i + 2] : 0);
    out += kAlphabet[n >> 18 & 63];
    out += kAlphabet[n >> 12 & 63];
    out += i + 1 < size ? kAlphabet[n >> 6 & 63] : '=';
    out += i + 2 < size ? kAlphabet[n & 63] : '=';
  }
  return out;
}

std::vector<uint8_t> base64_decode(std::string_view text, size_t max_bytes) {
  size_t start = 0;
  if (text.substr(0, 5) == "data:") {
    const size_t comma = text.find(',');
    if (comma == std::string_view::npos ||
        text.substr(0, comma).find(";base64") == std::string_view::npos)
      throw Base64Error("a data URL must be \"data:<type>;base64,<data>\"");
    start = comma + 1;
  }
  std::vector<uint8_t> out;
  uint32_t bits = 0;
  int have = 0, padding = 0;
  for (size_t i = start; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\r' || c == '\n') continue;
    if (c == '=') {
      ++padding;
      continue;
    }
    const int v = value_of(c);
    if (v < 0 || padding > 0)
      throw Base64Error("base64: " + std::string(v < 0 ? "invalid character" : "data after '='") +
                        " at position " + std::to_string(i));
    bits = bits << 6 | uint32_t(v);
    have += 6;
    if (have >= 8) {
      have -= 8;
      if (out.size() >= max_bytes)
        throw Base64Error("base64: more than " + std::to_string(max_bytes) + " bytes");
      out.push_back(uint8_t(bits >> have & 0xff));
    }
  }
  // What is left is 0, 2 or 4 bits; 6 means one character of a group too many.
  if (have == 6) throw Base64Error("base64: the data ends in the middle of a byte");
  if (padding > 2) throw Base64Error("base64: too much '=' padding");
  return out;
}

}  // namespace slv
