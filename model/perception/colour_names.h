// Colour words in instructions and the colour-space maths for grounding them in image regions.
//
// The table holds the 148 CSS Color Module Level 4 named colours (the X11 names as CSS defines
// them, grey and gray spellings both) with their exact sRGB values, plus a short list of common
// colour words CSS lacks, with values from the xkcd colour survey (Randall Munroe, 2010,
// https://xkcd.com/color/rgb.txt, CC0), chosen because it records what people call a colour.
//
// Names are matched case-insensitively, and spaces and hyphens inside a name are ignored: the
// CSS keyword "lightseagreen" is also "light sea green", "Light-Sea-Green" or "lightsea green".
// A few CSS values are not what the word means in everyday speech (CSS "azure" is nearly white,
// "darkgray" is lighter than "gray", "green" is a dark green, "khaki" is pale); the table keeps
// the CSS values and marks them. Some names are also everyday nouns ("orange", "lime",
// "tomato", "chocolate", "cherry"), and find_colour_words reports them wherever they appear.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace slv {

using Srgb8 = std::array<uint8_t, 3>;

enum class ColourSource {
  kCss,   // CSS Color Module Level 4 named colour
  kXkcd,  // xkcd colour survey (a colour word CSS lacks)
};

struct NamedColour {
  std::string_view name;  // canonical spelling: the CSS keyword, or the words as xkcd spells them
  Srgb8 srgb;
  ColourSource source;
};

// Every entry, the CSS names first (alphabetical), then the non-CSS words. No two entries have
// the same name once case, spaces and hyphens are ignored.
const std::vector<NamedColour>& named_colours();

struct ColourMention {
  std::string name;  // canonical table name
  Srgb8 srgb;
  size_t begin, end;  // byte offsets of the words in the text: [begin, end)
};

// The colour names in text, in order of appearance. Words are maximal runs of ASCII letters;
// every other byte (digits, punctuation, any non-ASCII byte) separates words. Only whole words
// match ("redo", "bluetooth" and "reddish" have no mention). A name of several words matches
// when the words are separated only by spaces, tabs or hyphens, and the longest name starting
// at a word wins ("light sea green" is one mention, "navy blue" is one mention). Words that are
// colour names only inside a compound ("light", "dark", "sea", "bright") never match alone.
// Never throws on any input bytes other than by running out of memory.
std::vector<ColourMention> find_colour_words(const std::string& text);

// The value of a table name: case-insensitive, spaces, tabs and hyphens ignored, any other
// character makes it no name.
std::optional<Srgb8> colour_by_name(const std::string& name);

// CIELAB (CIE 1976 L*a*b*), D65 reference white, 2-degree observer.
struct Lab {
  double L, a, b;
};

// 8-bit sRGB, IEC 61966-2-1 companding.
Lab srgb_to_lab(Srgb8 srgb);
// Non-linear sRGB components in [0, 1] (for example a region's mean colour); values outside
// are clamped to [0, 1], and a NaN component gives NaN.
Lab srgb_to_lab(double r, double g, double b);

// CIE76: the Euclidean distance in L*a*b*.
double delta_e76(const Lab& x, const Lab& y);
// CIEDE2000 as in Sharma, Wu & Dalal, "The CIEDE2000 Color-Difference Formula: Implementation
// Notes, Supplementary Test Data, and Mathematical Observations", Color Research and Application
// 30(1), 2005, with kC = kH = 1 and kL = lightness_weight (1 is the reference condition; 2, as in
// textile matching, counts lightness half). Symmetric in its arguments.
double delta_e2000(const Lab& x, const Lab& y, double lightness_weight = 1);

}  // namespace slv
