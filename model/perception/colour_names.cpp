#include "perception/colour_names.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <unordered_map>

namespace slv {
namespace {

struct Entry {
  const char* name;
  uint8_t r, g, b;
};

// CSS Color Module Level 4, section 6.1 "Named Colors" (https://www.w3.org/TR/css-color-4/).
constexpr Entry kCss[] = {
    {"aliceblue", 240, 248, 255},
    {"antiquewhite", 250, 235, 215},
    {"aqua", 0, 255, 255},  // the same value as "cyan"
    {"aquamarine", 127, 255, 212},
    {"azure", 240, 255, 255},  // nearly white; everyday "azure" is a bright sky blue
    {"beige", 245, 245, 220},
    {"bisque", 255, 228, 196},
    {"black", 0, 0, 0},
    {"blanchedalmond", 255, 235, 205},
    {"blue", 0, 0, 255},
    {"blueviolet", 138, 43, 226},
    {"brown", 165, 42, 42},  // a reddish brown
    {"burlywood", 222, 184, 135},
    {"cadetblue", 95, 158, 160},
    {"chartreuse", 127, 255, 0},
    {"chocolate", 210, 105, 30},  // an orange brown, lighter than the food
    {"coral", 255, 127, 80},
    {"cornflowerblue", 100, 149, 237},
    {"cornsilk", 255, 248, 220},
    {"crimson", 220, 20, 60},
    {"cyan", 0, 255, 255},
    {"darkblue", 0, 0, 139},
    {"darkcyan", 0, 139, 139},
    {"darkgoldenrod", 184, 134, 11},
    {"darkgray", 169, 169, 169},  // lighter than "gray" (an X11 legacy)
    {"darkgreen", 0, 100, 0},
    {"darkgrey", 169, 169, 169},  // lighter than "grey"
    {"darkkhaki", 189, 183, 107},
    {"darkmagenta", 139, 0, 139},
    {"darkolivegreen", 85, 107, 47},
    {"darkorange", 255, 140, 0},
    {"darkorchid", 153, 50, 204},
    {"darkred", 139, 0, 0},
    {"darksalmon", 233, 150, 122},
    {"darkseagreen", 143, 188, 143},
    {"darkslateblue", 72, 61, 139},
    {"darkslategray", 47, 79, 79},
    {"darkslategrey", 47, 79, 79},
    {"darkturquoise", 0, 206, 209},
    {"darkviolet", 148, 0, 211},
    {"deeppink", 255, 20, 147},
    {"deepskyblue", 0, 191, 255},
    {"dimgray", 105, 105, 105},
    {"dimgrey", 105, 105, 105},
    {"dodgerblue", 30, 144, 255},
    {"firebrick", 178, 34, 34},
    {"floralwhite", 255, 250, 240},
    {"forestgreen", 34, 139, 34},
    {"fuchsia", 255, 0, 255},  // the same value as "magenta"
    {"gainsboro", 220, 220, 220},
    {"ghostwhite", 248, 248, 255},
    {"gold", 255, 215, 0},
    {"goldenrod", 218, 165, 32},
    {"gray", 128, 128, 128},
    {"green", 0, 128, 0},  // a dark green; the full-intensity green is "lime"
    {"greenyellow", 173, 255, 47},
    {"grey", 128, 128, 128},
    {"honeydew", 240, 255, 240},
    {"hotpink", 255, 105, 180},
    {"indianred", 205, 92, 92},
    {"indigo", 75, 0, 130},
    {"ivory", 255, 255, 240},
    {"khaki", 240, 230, 140},  // a pale yellow; everyday khaki is a darker olive brown
    {"lavender", 230, 230, 250},
    {"lavenderblush", 255, 240, 245},
    {"lawngreen", 124, 252, 0},
    {"lemonchiffon", 255, 250, 205},
    {"lightblue", 173, 216, 230},
    {"lightcoral", 240, 128, 128},
    {"lightcyan", 224, 255, 255},
    {"lightgoldenrodyellow", 250, 250, 210},
    {"lightgray", 211, 211, 211},
    {"lightgreen", 144, 238, 144},
    {"lightgrey", 211, 211, 211},
    {"lightpink", 255, 182, 193},
    {"lightsalmon", 255, 160, 122},
    {"lightseagreen", 32, 178, 170},
    {"lightskyblue", 135, 206, 250},
    {"lightslategray", 119, 136, 153},
    {"lightslategrey", 119, 136, 153},
    {"lightsteelblue", 176, 196, 222},
    {"lightyellow", 255, 255, 224},
    {"lime", 0, 255, 0},
    {"limegreen", 50, 205, 50},
    {"linen", 250, 240, 230},
    {"magenta", 255, 0, 255},
    {"maroon", 128, 0, 0},
    {"mediumaquamarine", 102, 205, 170},
    {"mediumblue", 0, 0, 205},
    {"mediumorchid", 186, 85, 211},
    {"mediumpurple", 147, 112, 219},
    {"mediumseagreen", 60, 179, 113},
    {"mediumslateblue", 123, 104, 238},
    {"mediumspringgreen", 0, 250, 154},
    {"mediumturquoise", 72, 209, 204},
    {"mediumvioletred", 199, 21, 133},
    {"midnightblue", 25, 25, 112},
    {"mintcream", 245, 255, 250},
    {"mistyrose", 255, 228, 225},
    {"moccasin", 255, 228, 181},
    {"navajowhite", 255, 222, 173},
    {"navy", 0, 0, 128},
    {"oldlace", 253, 245, 230},
    {"olive", 128, 128, 0},
    {"olivedrab", 107, 142, 35},
    {"orange", 255, 165, 0},
    {"orangered", 255, 69, 0},
    {"orchid", 218, 112, 214},
    {"palegoldenrod", 238, 232, 170},
    {"palegreen", 152, 251, 152},
    {"paleturquoise", 175, 238, 238},
    {"palevioletred", 219, 112, 147},
    {"papayawhip", 255, 239, 213},
    {"peachpuff", 255, 218, 185},
    {"peru", 205, 133, 63},
    {"pink", 255, 192, 203},
    {"plum", 221, 160, 221},
    {"powderblue", 176, 224, 230},
    {"purple", 128, 0, 128},
    {"rebeccapurple", 102, 51, 153},
    {"red", 255, 0, 0},
    {"rosybrown", 188, 143, 143},
    {"royalblue", 65, 105, 225},
    {"saddlebrown", 139, 69, 19},
    {"salmon", 250, 128, 114},
    {"sandybrown", 244, 164, 96},
    {"seagreen", 46, 139, 87},
    {"seashell", 255, 245, 238},
    {"sienna", 160, 82, 45},
    {"silver", 192, 192, 192},
    {"skyblue", 135, 206, 235},
    {"slateblue", 106, 90, 205},
    {"slategray", 112, 128, 144},
    {"slategrey", 112, 128, 144},
    {"snow", 255, 250, 250},
    {"springgreen", 0, 255, 127},
    {"steelblue", 70, 130, 180},
    {"tan", 210, 180, 140},
    {"teal", 0, 128, 128},
    {"thistle", 216, 191, 216},
    {"tomato", 255, 99, 71},
    {"turquoise", 64, 224, 208},
    {"violet", 238, 130, 238},  // a light pinkish purple; everyday violet is a bluish purple
    {"wheat", 245, 222, 179},
    {"white", 255, 255, 255},
    {"whitesmoke", 245, 245, 245},
    {"yellow", 255, 255, 0},
    {"yellowgreen", 154, 205, 50},
};

// Colour words CSS lacks, with the values of the same names in the xkcd colour survey
// (https://xkcd.com/color/rgb.txt, CC0; also matplotlib's "xkcd:" colours). Names that are CSS
// keywords once spaces are dropped ("light blue", "sky blue", "forest green", "royal blue",
// "dark red") are CSS entries and keep their CSS values.
constexpr Entry kXkcd[] = {
    {"scarlet", 190, 1, 25},          // #be0119
    {"ruby", 202, 1, 71},             // #ca0147
    {"cherry", 207, 2, 52},           // #cf0234
    {"carmine", 157, 2, 22},          // #9d0216
    {"claret", 104, 0, 24},           // #680018
    {"burgundy", 97, 0, 35},          // #610023
    {"cerise", 222, 12, 98},          // #de0c62
    {"raspberry", 176, 1, 73},        // #b00149
    {"vermillion", 244, 50, 12},      // #f4320c (xkcd's spelling)
    {"vermilion", 244, 50, 12},       // the usual spelling, xkcd's "vermillion"
    {"rose", 207, 98, 117},           // #cf6275
    {"mahogany", 74, 1, 0},           // #4a0100
    {"rust", 168, 60, 9},             // #a83c09
    {"terracotta", 202, 102, 65},     // #ca6641
    {"copper", 182, 99, 37},          // #b66325
    {"bronze", 168, 121, 0},          // #a87900
    {"amber", 254, 179, 8},           // #feb308
    {"saffron", 254, 178, 9},         // #feb209
    {"mustard", 206, 179, 1},         // #ceb301
    {"ochre", 191, 144, 5},           // #bf9005
    {"peach", 255, 176, 124},         // #ffb07c
    {"cream", 255, 255, 194},         // #ffffc2
    {"taupe", 185, 162, 129},         // #b9a281
    {"charcoal", 52, 56, 55},         // #343837
    {"emerald", 1, 160, 73},          // #01a049
    {"jade", 31, 167, 116},           // #1fa774
    {"mint", 159, 254, 176},          // #9ffeb0
    {"sage", 135, 174, 115},          // #87ae73
    {"cobalt", 30, 72, 143},          // #1e488f
    {"sapphire", 33, 56, 171},        // #2138ab
    {"ultramarine", 32, 0, 177},      // #2000b1
    {"cerulean", 4, 133, 209},        // #0485d1
    {"denim", 59, 99, 140},           // #3b638c
    {"periwinkle", 142, 130, 254},    // #8e82fe
    {"lilac", 206, 162, 253},         // #cea2fd
    {"mauve", 174, 113, 129},         // #ae7181
    {"amethyst", 155, 95, 192},       // #9b5fc0
    {"aubergine", 61, 7, 52},         // #3d0734
    {"navy blue", 0, 17, 70},         // #001146
    {"bright red", 255, 0, 13},       // #ff000d
    {"bright green", 1, 255, 7},      // #01ff07
    {"bright blue", 1, 101, 252},     // #0165fc
    {"bright yellow", 255, 253, 1},   // #fffd01
    {"bright orange", 255, 91, 0},    // #ff5b00
    {"bright purple", 190, 3, 253},   // #be03fd
    {"bright pink", 254, 1, 177},     // #fe01b1
    {"light red", 255, 71, 76},       // #ff474c
    {"light orange", 253, 170, 72},   // #fdaa48
    {"light purple", 191, 119, 246},  // #bf77f6
    {"light brown", 173, 129, 80},    // #ad8150
    {"dark yellow", 213, 182, 10},    // #d5b60a
    {"dark purple", 53, 6, 62},       // #35063e
    {"dark pink", 203, 65, 107},      // #cb416b
    {"dark brown", 52, 28, 2},        // #341c02
    {"deep red", 154, 2, 0},          // #9a0200
    {"deep blue", 4, 2, 115},         // #040273
    {"deep purple", 54, 1, 63},       // #36013f
    {"pale blue", 208, 254, 254},     // #d0fefe
    {"pale yellow", 255, 255, 132},   // #ffff84
    {"pale pink", 255, 207, 220},     // #ffcfdc
    {"baby blue", 162, 207, 254},     // #a2cffe
    {"sea blue", 4, 116, 149},        // #047495
    {"ocean blue", 3, 113, 156},      // #03719c
    {"cobalt blue", 3, 10, 167},      // #030aa7
    {"olive green", 103, 122, 4},     // #677a04
    {"emerald green", 2, 143, 30},    // #028f1e
    {"bottle green", 4, 74, 5},       // #044a05
    {"mint green", 143, 255, 159},    // #8fff9f
    {"kelly green", 2, 171, 46},      // #02ab2e
    {"hunter green", 11, 64, 8},      // #0b4008
    {"neon green", 12, 255, 12},      // #0cff0c
    {"neon pink", 254, 1, 154},       // #fe019a
    {"blood red", 152, 0, 2},         // #980002
    {"brick red", 143, 20, 2},        // #8f1402
    {"cherry red", 247, 2, 42},       // #f7022a
    {"wine red", 123, 3, 35},         // #7b0323
    {"burnt orange", 192, 78, 1},     // #c04e01
    {"lemon yellow", 253, 255, 56},   // #fdff38
};

bool is_letter(unsigned char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z');
}
char lower(unsigned char c) {
  return static_cast<char>(c >= 'A' && c <= 'Z' ? c + ('a' - 'A') : c);
}
bool is_joiner(unsigned char c) {
  return c == ' ' || c == '\t' || c == '-';
}

// The lookup key of a name: its letters, lower-cased; nullopt if it has any other character
// than a letter or a joiner.
std::optional<std::string> key_of(std::string_view name) {
  std::string key;
  key.reserve(name.size());
  for (unsigned char c : name) {
    if (is_letter(c))
      key.push_back(lower(c));
    else if (!is_joiner(c))
      return std::nullopt;
  }
  return key;
}

struct Table {
  std::vector<NamedColour> entries;
  std::unordered_map<std::string, size_t> by_key;  // key -> index into entries
  size_t longest_key = 0;

  Table() {
    entries.reserve(std::size(kCss) + std::size(kXkcd));
    for (const Entry& e : kCss) entries.push_back({e.name, {e.r, e.g, e.b}, ColourSource::kCss});
    for (const Entry& e : kXkcd) entries.push_back({e.name, {e.r, e.g, e.b}, ColourSource::kXkcd});
    for (size_t i = 0; i < entries.size(); ++i) {
      std::string key = *key_of(entries[i].name);
      longest_key = std::max(longest_key, key.size());
      by_key.emplace(std::move(key), i);  // the tests check that no key repeats
    }
  }

  const NamedColour* find(const std::string& key) const {
    auto it = by_key.find(key);
    return it == by_key.end() ? nullptr : &entries[it->second];
  }
};

const Table& table() {
  static const Table t;
  return t;
}

struct Word {
  size_t begin, end;
  bool joins_next;  // only joiners stand between this word and the next
};

std::vector<Word> split_words(const std::string& text) {
  std::vector<Word> words;
  size_t i = 0;
  const size_t n = text.size();
  while (i < n) {
    if (!is_letter(static_cast<unsigned char>(text[i]))) {
      ++i;
      continue;
    }
    const size_t begin = i;
    while (i < n && is_letter(static_cast<unsigned char>(text[i]))) ++i;
    words.push_back({begin, i, false});
    size_t j = i;
    while (j < n && is_joiner(static_cast<unsigned char>(text[j]))) ++j;
    words.back().joins_next = j > i && j < n && is_letter(static_cast<unsigned char>(text[j]));
    i = j;
  }
  return words;
}

}  // namespace

const std::vector<NamedColour>& named_colours() {
  return table().entries;
}

std::vector<ColourMention> find_colour_words(const std::string& text) {
  const Table& t = table();
  const std::vector<Word> words = split_words(text);
  std::vector<ColourMention> mentions;
  std::string key;
  size_t w = 0;
  while (w < words.size()) {
    // Extend word by word while the words join and the key can still be a name; keep the last
    // (longest) hit.
    key.clear();
    const NamedColour* best = nullptr;
    size_t best_last = w;
    for (size_t v = w; v < words.size(); ++v) {
      const size_t len = words[v].end - words[v].begin;
      if (key.size() + len > t.longest_key) break;
      for (size_t k = words[v].begin; k < words[v].end; ++k)
        key.push_back(lower(static_cast<unsigned char>(text[k])));
      if (const NamedColour* hit = t.find(key)) {
        best = hit;
        best_last = v;
      }
      if (!words[v].joins_next) break;
    }
    if (best == nullptr) {
      ++w;
      continue;
    }
    mentions.push_back({std::string(best->name), best->srgb, words[w].begin, words[best_last].end});
    w = best_last + 1;
  }
  return mentions;
}

std::optional<Srgb8> colour_by_name(const std::string& name) {
  const std::optional<std::string> key = key_of(name);
  if (!key) return std::nullopt;
  const NamedColour* hit = table().find(*key);
  if (hit == nullptr) return std::nullopt;
  return hit->srgb;
}

namespace {

// sRGB (IEC 61966-2-1) to linear light.
double linearise(double c) {
  c = c < 0.0 ? 0.0 : (c > 1.0 ? 1.0 : c);  // a NaN falls through both tests
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

// Linear sRGB to XYZ (D65), as given by Lindbloom for sRGB; each row sums to the white point.
constexpr double kM[3][3] = {
    {0.4124564, 0.3575761, 0.1804375},
    {0.2126729, 0.7151522, 0.0721750},
    {0.0193339, 0.1191920, 0.9503041},
};
constexpr double kWhite[3] = {kM[0][0] + kM[0][1] + kM[0][2], kM[1][0] + kM[1][1] + kM[1][2],
                              kM[2][0] + kM[2][1] + kM[2][2]};

// The CIE lightness function with its exact constants: epsilon = (6/29)^3, kappa = (29/3)^3.
double lab_f(double t) {
  constexpr double kEpsilon = 216.0 / 24389.0;
  constexpr double kKappa = 24389.0 / 27.0;
  return t > kEpsilon ? std::cbrt(t) : (kKappa * t + 16.0) / 116.0;
}

constexpr double kPi = 3.14159265358979323846;
double radians(double degrees) {
  return degrees * (kPi / 180.0);
}
double degrees(double radians) {
  return radians * (180.0 / kPi);
}

}  // namespace

Lab srgb_to_lab(double r, double g, double b) {
  const double rgb[3] = {linearise(r), linearise(g), linearise(b)};
  double f[3];
  for (int i = 0; i < 3; ++i) {
    const double xyz = kM[i][0] * rgb[0] + kM[i][1] * rgb[1] + kM[i][2] * rgb[2];
    f[i] = lab_f(xyz / kWhite[i]);
  }
  return {116.0 * f[1] - 16.0, 500.0 * (f[0] - f[1]), 200.0 * (f[1] - f[2])};
}

Lab srgb_to_lab(Srgb8 srgb) {
  return srgb_to_lab(srgb[0] / 255.0, srgb[1] / 255.0, srgb[2] / 255.0);
}

double delta_e76(const Lab& x, const Lab& y) {
  const double dL = x.L - y.L, da = x.a - y.a, db = x.b - y.b;
  return std::sqrt(dL * dL + da * da + db * db);
}

// Sharma, Wu & Dalal 2005, equations (1)-(22); angles in degrees as in the paper.
double delta_e2000(const Lab& x, const Lab& y, double lightness_weight) {
  constexpr double k25pow7 = 6103515625.0;  // 25^7
  // (2)-(7): a' with the G correction, C' and h'.
  const double c1 = std::hypot(x.a, x.b), c2 = std::hypot(y.a, y.b);
  const double c_mean7 = std::pow((c1 + c2) / 2.0, 7.0);
  const double g = 0.5 * (1.0 - std::sqrt(c_mean7 / (c_mean7 + k25pow7)));
  const double a1 = (1.0 + g) * x.a, a2 = (1.0 + g) * y.a;
  const double cp1 = std::hypot(a1, x.b), cp2 = std::hypot(a2, y.b);
  auto hue = [](double b, double a) {
    if (a == 0.0 && b == 0.0) return 0.0;
    const double h = degrees(std::atan2(b, a));
    return h < 0.0 ? h + 360.0 : h;
  };
  const double hp1 = hue(x.b, a1), hp2 = hue(y.b, a2);
  const bool achromatic = cp1 * cp2 == 0.0;

  // (8)-(12): differences.
  const double dLp = y.L - x.L;
  const double dCp = cp2 - cp1;
  double dhp = 0.0;
  if (!achromatic) {
    dhp = hp2 - hp1;
    if (dhp > 180.0)
      dhp -= 360.0;
    else if (dhp < -180.0)
      dhp += 360.0;
  }
  const double dHp = 2.0 * std::sqrt(cp1 * cp2) * std::sin(radians(dhp / 2.0));

  // (13)-(22): means, weights and the rotation term.
  const double Lp_mean = (x.L + y.L) / 2.0;
  const double Cp_mean = (cp1 + cp2) / 2.0;
  double hp_mean = hp1 + hp2;
  if (!achromatic) {
    if (std::fabs(hp1 - hp2) <= 180.0)
      hp_mean /= 2.0;
    else if (hp_mean < 360.0)
      hp_mean = (hp_mean + 360.0) / 2.0;
    else
      hp_mean = (hp_mean - 360.0) / 2.0;
  }
  const double t = 1.0 - 0.17 * std::cos(radians(hp_mean - 30.0)) +
                   0.24 * std::cos(radians(2.0 * hp_mean)) +
                   0.32 * std::cos(radians(3.0 * hp_mean + 6.0)) -
                   0.20 * std::cos(radians(4.0 * hp_mean - 63.0));
  const double d_theta = 30.0 * std::exp(-std::pow((hp_mean - 275.0) / 25.0, 2.0));
  const double cp_mean7 = std::pow(Cp_mean, 7.0);
  const double r_c = 2.0 * std::sqrt(cp_mean7 / (cp_mean7 + k25pow7));
  const double l50 = (Lp_mean - 50.0) * (Lp_mean - 50.0);
  const double s_l = 1.0 + 0.015 * l50 / std::sqrt(20.0 + l50);
  const double s_c = 1.0 + 0.045 * Cp_mean;
  const double s_h = 1.0 + 0.015 * Cp_mean * t;
  const double r_t = -std::sin(radians(2.0 * d_theta)) * r_c;

  const double l_term = dLp / (lightness_weight * s_l), c_term = dCp / s_c, h_term = dHp / s_h;
  return std::sqrt(l_term * l_term + c_term * c_term + h_term * h_term + r_t * c_term * h_term);
}

}  // namespace slv
