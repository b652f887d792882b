#include "text/unicode.h"

#include <algorithm>
#include <iterator>

namespace slv::text {
namespace {

struct Range {
  char32_t first, last;
};

bool in_ranges(const Range* begin, const Range* end, char32_t c) {
  // The first range that ends at or after c is the only one that can contain it.
  const Range* r =
      std::lower_bound(begin, end, c, [](const Range& a, char32_t v) { return a.last < v; });
  return r != end && r->first <= c;
}

// \p{L} above ASCII, sorted. Exact up to U+00FF; coarse block runs beyond (see unicode.h).
constexpr Range kLetters[] = {
    {0x00AA, 0x00AA},   {0x00B5, 0x00B5},   {0x00BA, 0x00BA},   {0x00C0, 0x00D6},
    {0x00D8, 0x00F6},   {0x00F8, 0x02C1},   {0x02C6, 0x02D1},   {0x02E0, 0x02E4},
    {0x0370, 0x0374},   {0x0376, 0x037D},   {0x0386, 0x0386},   {0x0388, 0x03F5},
    {0x03F7, 0x0481},   {0x048A, 0x052F},   {0x0531, 0x0556},   {0x0560, 0x0588},
    {0x05D0, 0x05EA},   {0x0620, 0x064A},   {0x0671, 0x06D3},   {0x0710, 0x072F},
    {0x074D, 0x077F},   {0x0780, 0x07A5},   {0x08A0, 0x08C9},   {0x0904, 0x0939},
    {0x0958, 0x0961},   {0x0985, 0x09B9},   {0x0A05, 0x0A39},   {0x0A85, 0x0AB9},
    {0x0B05, 0x0B39},   {0x0B85, 0x0BB9},   {0x0C05, 0x0C39},   {0x0C85, 0x0CB9},
    {0x0D05, 0x0D3A},   {0x0D85, 0x0DC6},   {0x0E01, 0x0E30},   {0x0E40, 0x0E46},
    {0x0E81, 0x0EB0},   {0x0F40, 0x0F6C},   {0x1000, 0x102A},   {0x10A0, 0x10FA},
    {0x10FC, 0x135A},   {0x13A0, 0x13F5},   {0x1401, 0x166C},   {0x16A0, 0x16EA},
    {0x1780, 0x17B3},   {0x1820, 0x1878},   {0x1D00, 0x1DBF},   {0x1E00, 0x1FBC},
    {0x2C00, 0x2CE4},   {0x2D00, 0x2D25},   {0x2D30, 0x2D67},   {0x2D80, 0x2D96},
    {0x3041, 0x3096},   {0x309D, 0x309F},   {0x30A1, 0x30FA},   {0x30FC, 0x30FF},
    {0x3105, 0x312F},   {0x3131, 0x318E},   {0x31A0, 0x31BF},   {0x31F0, 0x31FF},
    {0x3400, 0x4DBF},   {0x4E00, 0x9FFF},   {0xA000, 0xA48C},   {0xA4D0, 0xA60C},
    {0xA640, 0xA66E},   {0xA722, 0xA7CA},   {0xAB30, 0xAB5A},   {0xAC00, 0xD7A3},
    {0xF900, 0xFA6D},   {0xFB00, 0xFB06},   {0xFB46, 0xFBB1},   {0xFBD3, 0xFD3D},
    {0xFD50, 0xFDC7},   {0xFE70, 0xFEFC},   {0xFF21, 0xFF3A},   {0xFF41, 0xFF5A},
    {0xFF66, 0xFFDC},   {0x10000, 0x100FA}, {0x10300, 0x1034A}, {0x10400, 0x1049D},
    {0x1D400, 0x1D6C0}, {0x20000, 0x2FA1F}, {0x30000, 0x3134A},
};

// \p{N} above ASCII, sorted.
constexpr Range kNumbers[] = {
    {0x00B2, 0x00B3}, {0x00B9, 0x00B9},   {0x00BC, 0x00BE},   {0x0660, 0x0669}, {0x06F0, 0x06F9},
    {0x07C0, 0x07C9}, {0x0966, 0x096F},   {0x09E6, 0x09EF},   {0x0A66, 0x0A6F}, {0x0AE6, 0x0AEF},
    {0x0B66, 0x0B6F}, {0x0BE6, 0x0BF2},   {0x0C66, 0x0C6F},   {0x0CE6, 0x0CEF}, {0x0D66, 0x0D78},
    {0x0E50, 0x0E59}, {0x0ED0, 0x0ED9},   {0x0F20, 0x0F33},   {0x1040, 0x1049}, {0x1369, 0x137C},
    {0x17E0, 0x17E9}, {0x1810, 0x1819},   {0x2070, 0x2070},   {0x2074, 0x2079}, {0x2080, 0x2089},
    {0x2150, 0x2182}, {0x2185, 0x2189},   {0x2460, 0x249B},   {0x24EA, 0x24FF}, {0x2776, 0x2793},
    {0x3007, 0x3007}, {0x3021, 0x3029},   {0x3038, 0x303A},   {0x3220, 0x3229}, {0x3280, 0x3289},
    {0xFF10, 0xFF19}, {0x1D7CE, 0x1D7FF}, {0x1F100, 0x1F10C},
};

// White_Space, exact.
constexpr Range kSpaces[] = {
    {0x0009, 0x000D}, {0x0020, 0x0020}, {0x0085, 0x0085}, {0x00A0, 0x00A0}, {0x1680, 0x1680},
    {0x2000, 0x200A}, {0x2028, 0x2029}, {0x202F, 0x202F}, {0x205F, 0x205F}, {0x3000, 0x3000},
};

// Precomposed Latin-1 and Latin Extended-A letters, grouped by combining mark: bases[i] + mark
// composes to the i-th character of `composed`.
struct Composition {
  char32_t mark;
  const char* bases;
  const char* composed;
};
constexpr Composition kCompositions[] = {
    {0x0300, "AEIOUaeiou", "ÀÈÌÒÙàèìòù"},
    {0x0301, "AEIOUYaeiouyCcLlNnRrSsZz", "ÁÉÍÓÚÝáéíóúýĆćĹĺŃńŔŕŚśŹź"},
    {0x0302, "AEIOUaeiouCcGgHhJjSsWwYy", "ÂÊÎÔÛâêîôûĈĉĜĝĤĥĴĵŜŝŴŵŶŷ"},
    {0x0303, "ANOanoIiUu", "ÃÑÕãñõĨĩŨũ"},
    {0x0304, "AaEeIiOoUu", "ĀāĒēĪīŌōŪū"},
    {0x0306, "AaEeGgIiOoUu", "ĂăĔĕĞğĬĭŎŏŬŭ"},
    {0x0307, "CcEeGgIZz", "ĊċĖėĠġİŻż"},
    {0x0308, "AEIOUaeiouyY", "ÄËÏÖÜäëïöüÿŸ"},
    {0x030A, "AaUu", "ÅåŮů"},
    {0x030B, "OoUu", "ŐőŰű"},
    {0x030C, "CcDdEeLlNnRrSsTtZz", "ČčĎďĚěĽľŇňŘřŠšŤťŽž"},
    {0x0327, "CcGgKkLlNnRrSsTt", "ÇçĢģĶķĻļŅņŖŗŞşŢţ"},
    {0x0328, "AaEeIiUu", "ĄąĘęĮįŲų"},
};

// The precomposed UTF-8 of base + mark, or an empty view when there is none in the table.
std::string_view compose(char base, char32_t mark) {
  for (const Composition& c : kCompositions) {
    if (c.mark != mark) continue;
    const size_t i = std::string_view(c.bases).find(base);
    if (i == std::string_view::npos) return {};
    // Every composed letter is two bytes of UTF-8 (U+00C0..U+017F).
    return std::string_view(c.composed + 2 * i, 2);
  }
  return {};
}

bool is_continuation(unsigned char b) {
  return (b & 0xC0) == 0x80;
}

}  // namespace

Utf8Char next_char(std::string_view text, size_t pos) {
  const auto byte = [&](size_t i) { return static_cast<unsigned char>(text[pos + i]); };
  const unsigned char lead = byte(0);
  if (lead < 0x80) return {lead, 1};
  size_t length;
  char32_t cp;
  if (lead >= 0xC2 && lead <= 0xDF) {
    length = 2, cp = lead & 0x1F;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    length = 3, cp = lead & 0x0F;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    length = 4, cp = lead & 0x07;
  } else {
    return {kInvalidChar, 1};  // a continuation byte, C0/C1 (always overlong) or F5..FF
  }
  if (pos + length > text.size()) return {kInvalidChar, 1};
  for (size_t i = 1; i < length; ++i) {
    if (!is_continuation(byte(i))) return {kInvalidChar, 1};
    cp = (cp << 6) | (byte(i) & 0x3F);
  }
  const bool overlong = (length == 3 && cp < 0x800) || (length == 4 && cp < 0x10000);
  const bool surrogate = cp >= 0xD800 && cp <= 0xDFFF;
  if (overlong || surrogate || cp > 0x10FFFF) return {kInvalidChar, 1};
  return {cp, length};
}

std::string encode_utf8(char32_t c) {
  std::string out;
  if (c < 0x80) {
    out += static_cast<char>(c);
  } else if (c < 0x800) {
    out += static_cast<char>(0xC0 | (c >> 6));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else if (c < 0x10000) {
    out += static_cast<char>(0xE0 | (c >> 12));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  } else {
    out += static_cast<char>(0xF0 | (c >> 18));
    out += static_cast<char>(0x80 | ((c >> 12) & 0x3F));
    out += static_cast<char>(0x80 | ((c >> 6) & 0x3F));
    out += static_cast<char>(0x80 | (c & 0x3F));
  }
  return out;
}

bool is_letter(char32_t c) {
  if (c < 0x80) return (c | 0x20) >= 'a' && (c | 0x20) <= 'z';
  return in_ranges(std::begin(kLetters), std::end(kLetters), c);
}

bool is_number(char32_t c) {
  if (c < 0x80) return c >= '0' && c <= '9';
  return in_ranges(std::begin(kNumbers), std::end(kNumbers), c);
}

bool is_space(char32_t c) {
  return in_ranges(std::begin(kSpaces), std::end(kSpaces), c);
}

bool is_valid_utf8(std::string_view text) {
  for (size_t pos = 0; pos < text.size();) {
    const Utf8Char ch = next_char(text, pos);
    if (ch.code_point == kInvalidChar) return false;
    pos += ch.length;
  }
  return true;
}

std::string nfc(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (size_t pos = 0; pos < text.size();) {
    const Utf8Char ch = next_char(text, pos);
    // Every mark in the table is two bytes (U+0300..U+036F); the base is the previous ASCII byte.
    if (ch.length == 2 && ch.code_point >= 0x0300 && ch.code_point <= 0x036F && !out.empty() &&
        static_cast<unsigned char>(out.back()) < 0x80) {
      const std::string_view composed = compose(out.back(), ch.code_point);
      if (!composed.empty()) {
        out.back() = composed[0];
        out += composed[1];
        pos += ch.length;
        continue;
      }
    }
    out.append(text, pos, ch.length);
    pos += ch.length;
  }
  return out;
}

}  // namespace slv::text
