// Colour words: the CSS table and its extras, finding colour names in instructions, sRGB to
// CIELAB, and CIE76 / CIEDE2000 colour differences against published values.
#include <gtest/gtest.h>

#include <cctype>
#include <cstdint>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "perception/colour_names.h"

namespace slv {
namespace {

// CSS Color Module Level 4 section 6.1, transcribed separately from the table under test.
constexpr const char* kCssReference = R"(
aliceblue F0F8FF antiquewhite FAEBD7 aqua 00FFFF aquamarine 7FFFD4 azure F0FFFF
beige F5F5DC bisque FFE4C4 black 000000 blanchedalmond FFEBCD blue 0000FF
blueviolet 8A2BE2 brown A52A2A burlywood DEB887 cadetblue 5F9EA0 chartreuse 7FFF00
chocolate D2691E coral FF7F50 cornflowerblue 6495ED cornsilk FFF8DC crimson DC143C
cyan 00FFFF darkblue 00008B darkcyan 008B8B darkgoldenrod B8860B darkgray A9A9A9
darkgreen 006400 darkgrey A9A9A9 darkkhaki BDB76B darkmagenta 8B008B
darkolivegreen 556B2F darkorange FF8C00 darkorchid 9932CC darkred 8B0000
darksalmon E9967A darkseagreen 8FBC8F darkslateblue 483D8B darkslategray 2F4F4F
darkslategrey 2F4F4F darkturquoise 00CED1 darkviolet 9400D3 deeppink FF1493
deepskyblue 00BFFF dimgray 696969 dimgrey 696969 dodgerblue 1E90FF firebrick B22222
floralwhite FFFAF0 forestgreen 228B22 fuchsia FF00FF gainsboro DCDCDC
ghostwhite F8F8FF gold FFD700 goldenrod DAA520 gray 808080 green 008000
greenyellow ADFF2F grey 808080 honeydew F0FFF0 hotpink FF69B4 indianred CD5C5C
indigo 4B0082 ivory FFFFF0 khaki F0E68C lavender E6E6FA lavenderblush FFF0F5
lawngreen 7CFC00 lemonchiffon FFFACD lightblue ADD8E6 lightcoral F08080
lightcyan E0FFFF lightgoldenrodyellow FAFAD2 lightgray D3D3D3 lightgreen 90EE90
lightgrey D3D3D3 lightpink FFB6C1 lightsalmon FFA07A lightseagreen 20B2AA
lightskyblue 87CEFA lightslategray 778899 lightslategrey 778899
lightsteelblue B0C4DE lightyellow FFFFE0 lime 00FF00 limegreen 32CD32 linen FAF0E6
magenta FF00FF maroon 800000 mediumaquamarine 66CDAA mediumblue 0000CD
mediumorchid BA55D3 mediumpurple 9370DB mediumseagreen 3CB371
mediumslateblue 7B68EE mediumspringgreen 00FA9A mediumturquoise 48D1CC
mediumvioletred C71585 midnightblue 191970 mintcream F5FFFA mistyrose FFE4E1
moccasin FFE4B5 navajowhite FFDEAD navy 000080 oldlace FDF5E6 olive 808000
olivedrab 6B8E23 orange FFA500 orangered FF4500 orchid DA70D6 palegoldenrod EEE8AA
palegreen 98FB98 paleturquoise AFEEEE palevioletred DB7093 papayawhip FFEFD5
peachpuff FFDAB9 peru CD853F pink FFC0CB plum DDA0DD powderblue B0E0E6
purple 800080 rebeccapurple 663399 red FF0000 rosybrown BC8F8F royalblue 4169E1
saddlebrown 8B4513 salmon FA8072 sandybrown F4A460 seagreen 2E8B57 seashell FFF5EE
sienna A0522D silver C0C0C0 skyblue 87CEEB slateblue 6A5ACD slategray 708090
slategrey 708090 snow FFFAFA springgreen 00FF7F steelblue 4682B4 tan D2B48C
teal 008080 thistle D8BFD8 tomato FF6347 turquoise 40E0D0 violet EE82EE
wheat F5DEB3 white FFFFFF whitesmoke F5F5F5 yellow FFFF00 yellowgreen 9ACD32
)";

struct Reference {
  std::string name;
  Srgb8 srgb;
};

std::vector<Reference> css_reference() {
  std::vector<Reference> out;
  std::istringstream in(kCssReference);
  std::string name, hex;
  while (in >> name >> hex) {
    const unsigned long v = std::stoul(hex, nullptr, 16);
    out.push_back({name, {uint8_t(v >> 16), uint8_t((v >> 8) & 0xff), uint8_t(v & 0xff)}});
  }
  return out;
}

std::string normalised(std::string_view name) {
  std::string key;
  for (char c : name)
    if (c != ' ' && c != '-')
      key.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(c))));
  return key;
}

std::vector<std::string> names_of(const std::vector<ColourMention>& mentions) {
  std::vector<std::string> names;
  for (const ColourMention& m : mentions) names.push_back(m.name);
  return names;
}

using Names = std::vector<std::string>;

// --- The table ------------------------------------------------------------------------------

TEST(ColourTable, HasExactlyTheCss148NamesWithTheirCssValues) {
  const std::vector<Reference> reference = css_reference();
  ASSERT_EQ(reference.size(), 148u);
  for (const Reference& r : reference) {
    const std::optional<Srgb8> got = colour_by_name(r.name);
    ASSERT_TRUE(got.has_value()) << r.name;
    EXPECT_EQ(*got, r.srgb) << r.name;
  }
  std::set<std::string> reference_names;
  for (const Reference& r : reference) reference_names.insert(r.name);
  size_t css_entries = 0;
  for (const NamedColour& c : named_colours()) {
    if (c.source != ColourSource::kCss) continue;
    ++css_entries;
    EXPECT_TRUE(reference_names.count(std::string(c.name))) << c.name << " is not a CSS name";
  }
  EXPECT_EQ(css_entries, 148u);
}

TEST(ColourTable, SpotChecksExactCssValues) {
  EXPECT_EQ(colour_by_name("crimson"), (Srgb8{220, 20, 60}));
  EXPECT_EQ(colour_by_name("navy"), (Srgb8{0, 0, 128}));
  EXPECT_EQ(colour_by_name("lime"), (Srgb8{0, 255, 0}));
  EXPECT_EQ(colour_by_name("green"), (Srgb8{0, 128, 0}));
  EXPECT_EQ(colour_by_name("rebeccapurple"), (Srgb8{102, 51, 153}));
  EXPECT_EQ(colour_by_name("azure"), (Srgb8{240, 255, 255}));  // CSS value, not sky blue
  EXPECT_EQ(colour_by_name("grey"), (Srgb8{128, 128, 128}));
  EXPECT_EQ(colour_by_name("gray"), (Srgb8{128, 128, 128}));
  EXPECT_EQ(colour_by_name("darkslategrey"), (Srgb8{47, 79, 79}));
  EXPECT_EQ(colour_by_name("darkslategray"), (Srgb8{47, 79, 79}));
  EXPECT_EQ(colour_by_name("lightgoldenrodyellow"), (Srgb8{250, 250, 210}));
}

TEST(ColourTable, NoTwoEntriesShareANameIgnoringCaseSpacesAndHyphens) {
  std::set<std::string> keys;
  for (const NamedColour& c : named_colours())
    EXPECT_TRUE(keys.insert(normalised(c.name)).second) << c.name;
  EXPECT_EQ(keys.size(), named_colours().size());
}

TEST(ColourTable, NonCssWordsHaveXkcdSurveyValues) {
  EXPECT_EQ(colour_by_name("scarlet"), (Srgb8{190, 1, 25}));
  EXPECT_EQ(colour_by_name("cerulean"), (Srgb8{4, 133, 209}));
  EXPECT_EQ(colour_by_name("ultramarine"), (Srgb8{32, 0, 177}));
  EXPECT_EQ(colour_by_name("navy blue"), (Srgb8{0, 17, 70}));
  EXPECT_EQ(colour_by_name("bright red"), (Srgb8{255, 0, 13}));
  EXPECT_EQ(colour_by_name("vermilion"), colour_by_name("vermillion"));
  size_t extras = 0;
  for (const NamedColour& c : named_colours()) extras += c.source == ColourSource::kXkcd;
  EXPECT_GE(extras, 20u);
}

TEST(ColourTable, CssCompoundsKeepCssValuesWhenSpelledAsWords) {
  // xkcd's "light blue" is 149,208,252; the CSS keyword wins.
  EXPECT_EQ(colour_by_name("light blue"), (Srgb8{173, 216, 230}));
  EXPECT_EQ(colour_by_name("royal blue"), (Srgb8{65, 105, 225}));
  EXPECT_EQ(colour_by_name("forest green"), (Srgb8{34, 139, 34}));
}

TEST(ColourByName, IgnoresCaseSpacesAndHyphens) {
  const Srgb8 lsg{32, 178, 170};
  EXPECT_EQ(colour_by_name("LightSeaGreen"), lsg);
  EXPECT_EQ(colour_by_name("light sea green"), lsg);
  EXPECT_EQ(colour_by_name("Light-Sea-Green"), lsg);
  EXPECT_EQ(colour_by_name("NAVYBLUE"), (Srgb8{0, 17, 70}));
  EXPECT_EQ(colour_by_name("sky-blue"), (Srgb8{135, 206, 235}));
}

TEST(ColourByName, RejectsNonNamesAndOtherCharacters) {
  EXPECT_FALSE(colour_by_name("light"));
  EXPECT_FALSE(colour_by_name("sea"));
  EXPECT_FALSE(colour_by_name("reddish"));
  EXPECT_FALSE(colour_by_name(""));
  EXPECT_FALSE(colour_by_name("red!"));
  EXPECT_FALSE(colour_by_name("re_d"));
  EXPECT_FALSE(colour_by_name(std::string("red\0", 4)));
}

// --- Finding colour words -------------------------------------------------------------------

TEST(FindColourWords, ReportsMentionsInOrderOfAppearance) {
  EXPECT_EQ(names_of(find_colour_words("Stack the red cube to the green")),
            (Names{"red", "green"}));
  EXPECT_EQ(names_of(find_colour_words("Put the navy cube on the lime one")),
            (Names{"navy", "lime"}));
  EXPECT_EQ(names_of(find_colour_words("green, then blue, then red")),
            (Names{"green", "blue", "red"}));
}

TEST(FindColourWords, PrefersTheLongestName) {
  EXPECT_EQ(names_of(find_colour_words("the light sea green mat")), (Names{"lightseagreen"}));
  EXPECT_EQ(names_of(find_colour_words("the navy blue cube")), (Names{"navy blue"}));
  EXPECT_EQ(names_of(find_colour_words("dark sea green and sea green")),
            (Names{"darkseagreen", "seagreen"}));
  EXPECT_EQ(names_of(find_colour_words("a light goldenrod yellow box")),
            (Names{"lightgoldenrodyellow"}));
}

TEST(FindColourWords, MatchesCompoundsSpacedJoinedOrHyphenated) {
  for (const char* text : {"the skyblue cube", "the sky blue cube", "the sky-blue cube",
                           "the Sky  Blue cube", "the sky - blue cube"}) {
    const std::vector<ColourMention> m = find_colour_words(text);
    ASSERT_EQ(m.size(), 1u) << text;
    EXPECT_EQ(m[0].name, "skyblue") << text;
    EXPECT_EQ(m[0].srgb, (Srgb8{135, 206, 235})) << text;
  }
  EXPECT_EQ(names_of(find_colour_words("light-sea-green")), (Names{"lightseagreen"}));
  EXPECT_EQ(names_of(find_colour_words("bright-red")), (Names{"bright red"}));
}

TEST(FindColourWords, PunctuationBetweenWordsBreaksACompound) {
  EXPECT_EQ(names_of(find_colour_words("sky, blue")), (Names{"blue"}));
  EXPECT_EQ(names_of(find_colour_words("light, sea green")), (Names{"seagreen"}));
  EXPECT_EQ(names_of(find_colour_words("the navy/blue cube")), (Names{"navy", "blue"}));
}

TEST(FindColourWords, MatchesWholeWordsOnly) {
  EXPECT_TRUE(find_colour_words("redo the bluetooth pairing, reddish tanned greenery").empty());
  EXPECT_TRUE(find_colour_words("infrared ultraviolet").empty());
  EXPECT_EQ(names_of(find_colour_words("(red) [blue]; 'tan'.")), (Names{"red", "blue", "tan"}));
}

TEST(FindColourWords, IsCaseInsensitive) {
  EXPECT_EQ(names_of(find_colour_words("Lift the CRIMSON block")), (Names{"crimson"}));
  EXPECT_EQ(names_of(find_colour_words("LiGhT sEa GrEeN")), (Names{"lightseagreen"}));
  EXPECT_EQ(names_of(find_colour_words("RED Red red")), (Names{"red", "red", "red"}));
}

TEST(FindColourWords, CompoundOnlyWordsDoNotMatchAlone) {
  EXPECT_TRUE(find_colour_words("light").empty());
  EXPECT_TRUE(find_colour_words("turn the light on in the dark by the sea").empty());
  EXPECT_TRUE(find_colour_words("bright medium pale deep hot sky").empty());
  EXPECT_EQ(names_of(find_colour_words("the light red")), (Names{"light red"}));
}

TEST(FindColourWords, OffsetsPointAtTheWords) {
  const std::string text = "Put the light sea green cube on the Navy-Blue mat, not red.";
  const std::vector<ColourMention> m = find_colour_words(text);
  ASSERT_EQ(m.size(), 3u);
  EXPECT_EQ(text.substr(m[0].begin, m[0].end - m[0].begin), "light sea green");
  EXPECT_EQ(text.substr(m[1].begin, m[1].end - m[1].begin), "Navy-Blue");
  EXPECT_EQ(text.substr(m[2].begin, m[2].end - m[2].begin), "red");
  EXPECT_EQ(m[0].begin, 8u);
  EXPECT_EQ(m[2].end, text.size() - 1);
}

TEST(FindColourWords, NonAsciiBytesSeparateWords) {
  const std::string text =
      "caf\xc3\xa9 \xffred\xff bl\xc3\xbc"
      "e";
  const std::vector<ColourMention> m = find_colour_words(text);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].name, "red");
  EXPECT_EQ(m[0].begin, 7u);
  EXPECT_EQ(m[0].end, 10u);
  const std::string with_nul = std::string("\0crimson\0", 9);
  EXPECT_EQ(names_of(find_colour_words(with_nul)), (Names{"crimson"}));
}

TEST(FindColourWords, GarbageBytesGiveOnlyValidMentions) {
  std::mt19937 rng(1234);
  const std::vector<std::string> words = {"red", "light", "sea", "green", "navy",   "-",
                                          " ",   "blue",  "sky", "grey",  "bright", "\xe2\x80\x94"};
  size_t found = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::string text;
    const int pieces = static_cast<int>(rng() % 40);
    for (int p = 0; p < pieces; ++p) {
      if (rng() % 2)
        text += words[rng() % words.size()];
      else
        text.push_back(static_cast<char>(rng() % 256));
    }
    const std::vector<ColourMention> mentions = find_colour_words(text);
    size_t previous_end = 0;
    for (const ColourMention& m : mentions) {
      ASSERT_LT(m.begin, m.end);
      ASSERT_LE(m.end, text.size());
      ASSERT_LE(previous_end, m.begin);
      previous_end = m.end;
      EXPECT_EQ(colour_by_name(text.substr(m.begin, m.end - m.begin)), m.srgb);
      EXPECT_EQ(colour_by_name(m.name), m.srgb);
    }
    found += mentions.size();
  }
  EXPECT_GT(found, 1000u);  // the generator does produce colour words
  const std::string long_word(100000, 'r');
  EXPECT_TRUE(find_colour_words(long_word).empty());
  EXPECT_EQ(find_colour_words(std::string(50000, '-') + "red").size(), 1u);
}

// --- CIELAB ---------------------------------------------------------------------------------

void expect_lab_near(const Lab& got, double L, double a, double b, double tolerance) {
  EXPECT_NEAR(got.L, L, tolerance);
  EXPECT_NEAR(got.a, a, tolerance);
  EXPECT_NEAR(got.b, b, tolerance);
}

TEST(SrgbToLab, WhiteAndBlackAreTheEndsOfTheLightnessAxis) {
  expect_lab_near(srgb_to_lab(Srgb8{255, 255, 255}), 100.0, 0.0, 0.0, 0.01);
  expect_lab_near(srgb_to_lab(Srgb8{0, 0, 0}), 0.0, 0.0, 0.0, 1e-9);
}

TEST(SrgbToLab, PrimariesMatchPublishedValues) {
  // sRGB primaries in CIELAB (D65), as tabulated e.g. by Lindbloom's calculator.
  expect_lab_near(srgb_to_lab(Srgb8{255, 0, 0}), 53.24, 80.09, 67.20, 0.05);
  expect_lab_near(srgb_to_lab(Srgb8{0, 255, 0}), 87.73, -86.18, 83.18, 0.05);
  expect_lab_near(srgb_to_lab(Srgb8{0, 0, 255}), 32.30, 79.19, -107.86, 0.05);
}

TEST(SrgbToLab, GreysAreNeutralAndDarkGreysUseTheLinearSegments) {
  const Lab grey = srgb_to_lab(Srgb8{128, 128, 128});
  EXPECT_NEAR(grey.L, 53.59, 0.01);
  EXPECT_NEAR(grey.a, 0.0, 1e-3);
  EXPECT_NEAR(grey.b, 0.0, 1e-3);
  // 1/255 lies on the sRGB linear segment (c / 12.92) and on the CIE one (L = kappa Y).
  const double y = (1.0 / 255.0) / 12.92;
  EXPECT_NEAR(srgb_to_lab(Srgb8{1, 1, 1}).L, 24389.0 / 27.0 * y, 1e-4);
}

TEST(SrgbToLab, FloatingInputsAgreeWithBytesAndAreClamped) {
  const Lab bytes = srgb_to_lab(Srgb8{220, 20, 60});
  expect_lab_near(srgb_to_lab(220 / 255.0, 20 / 255.0, 60 / 255.0), bytes.L, bytes.a, bytes.b,
                  1e-12);
  const Lab red = srgb_to_lab(Srgb8{255, 0, 0});
  expect_lab_near(srgb_to_lab(1.7, -0.3, -5.0), red.L, red.a, red.b, 1e-12);
}

// --- Colour differences ---------------------------------------------------------------------

TEST(DeltaE76, IsTheEuclideanDistanceInLab) {
  EXPECT_DOUBLE_EQ(delta_e76({50, 0, 0}, {53, 4, 0}), 5.0);
  EXPECT_DOUBLE_EQ(delta_e76({10, -3, 2}, {10, 9, -3}), 13.0);
  EXPECT_DOUBLE_EQ(delta_e76({10, -3, 2}, {10, -3, 2}), 0.0);
}

struct SharmaPair {
  Lab x, y;
  double de00;
};

// Sharma, Wu & Dalal (2005), Table 1: all 34 pairs with the published Delta E00.
const SharmaPair kSharma[] = {
    {{50.0000, 2.6772, -79.7751}, {50.0000, 0.0000, -82.7485}, 2.0425},
    {{50.0000, 3.1571, -77.2803}, {50.0000, 0.0000, -82.7485}, 2.8615},
    {{50.0000, 2.8361, -74.0200}, {50.0000, 0.0000, -82.7485}, 3.4412},
    {{50.0000, -1.3802, -84.2814}, {50.0000, 0.0000, -82.7485}, 1.0000},
    {{50.0000, -1.1848, -84.8006}, {50.0000, 0.0000, -82.7485}, 1.0000},
    {{50.0000, -0.9009, -85.5211}, {50.0000, 0.0000, -82.7485}, 1.0000},
    {{50.0000, 0.0000, 0.0000}, {50.0000, -1.0000, 2.0000}, 2.3669},
    {{50.0000, -1.0000, 2.0000}, {50.0000, 0.0000, 0.0000}, 2.3669},
    {{50.0000, 2.4900, -0.0010}, {50.0000, -2.4900, 0.0009}, 7.1792},
    {{50.0000, 2.4900, -0.0010}, {50.0000, -2.4900, 0.0010}, 7.1792},
    {{50.0000, 2.4900, -0.0010}, {50.0000, -2.4900, 0.0011}, 7.2195},
    {{50.0000, 2.4900, -0.0010}, {50.0000, -2.4900, 0.0012}, 7.2195},
    {{50.0000, -0.0010, 2.4900}, {50.0000, 0.0009, -2.4900}, 4.8045},
    {{50.0000, -0.0010, 2.4900}, {50.0000, 0.0010, -2.4900}, 4.8045},
    {{50.0000, -0.0010, 2.4900}, {50.0000, 0.0011, -2.4900}, 4.7461},
    {{50.0000, 2.5000, 0.0000}, {50.0000, 0.0000, -2.5000}, 4.3065},
    {{50.0000, 2.5000, 0.0000}, {73.0000, 25.0000, -18.0000}, 27.1492},
    {{50.0000, 2.5000, 0.0000}, {61.0000, -5.0000, 29.0000}, 22.8977},
    {{50.0000, 2.5000, 0.0000}, {56.0000, -27.0000, -3.0000}, 31.9030},
    {{50.0000, 2.5000, 0.0000}, {58.0000, 24.0000, 15.0000}, 19.4535},
    {{50.0000, 2.5000, 0.0000}, {50.0000, 3.1736, 0.5854}, 1.0000},
    {{50.0000, 2.5000, 0.0000}, {50.0000, 3.2972, 0.0000}, 1.0000},
    {{50.0000, 2.5000, 0.0000}, {50.0000, 1.8634, 0.5757}, 1.0000},
    {{50.0000, 2.5000, 0.0000}, {50.0000, 3.2592, 0.3350}, 1.0000},
    {{60.2574, -34.0099, 36.2677}, {60.4626, -34.1751, 39.4387}, 1.2644},
    {{63.0109, -31.0961, -5.8663}, {62.8187, -29.7946, -4.0864}, 1.2630},
    {{61.2901, 3.7196, -5.3901}, {61.4292, 2.2480, -4.9620}, 1.8731},
    {{35.0831, -44.1164, 3.7933}, {35.0232, -40.0716, 1.5901}, 1.8645},
    {{22.7233, 20.0904, -46.6940}, {23.0331, 14.9730, -42.5619}, 2.0373},
    {{36.4612, 47.8580, 18.3852}, {36.2715, 50.5065, 21.2231}, 1.4146},
    {{90.8027, -2.0831, 1.4410}, {91.1528, -1.6435, 0.0447}, 1.4441},
    {{90.9257, -0.5406, -0.9208}, {88.6381, -0.8985, -0.7239}, 1.5381},
    {{6.7747, -0.2908, -2.4247}, {5.8714, -0.0985, -2.2286}, 0.6377},
    {{2.0776, 0.0795, -1.1350}, {0.9033, -0.0636, -0.5514}, 0.9082},
};

TEST(DeltaE2000, MatchesAllSharmaWuDalalPairsInBothOrders) {
  int i = 1;
  for (const SharmaPair& p : kSharma) {
    EXPECT_NEAR(delta_e2000(p.x, p.y), p.de00, 1e-4) << "pair " << i;
    EXPECT_NEAR(delta_e2000(p.y, p.x), p.de00, 1e-4) << "pair " << i << " swapped";
    ++i;
  }
}

TEST(DeltaE2000, IsZeroForIdenticalColoursAndPositiveOtherwise) {
  for (const NamedColour& c : named_colours()) {
    const Lab lab = srgb_to_lab(c.srgb);
    EXPECT_EQ(delta_e2000(lab, lab), 0.0) << c.name;
  }
  EXPECT_GT(delta_e2000({50, 0, 0}, {50.1, 0, 0}), 0.0);
}

TEST(DeltaE2000, GroundsCrimsonNearerRedThanBlue) {
  const Lab crimson = srgb_to_lab(*colour_by_name("crimson"));
  const Lab red = srgb_to_lab(*colour_by_name("red"));
  const Lab blue = srgb_to_lab(*colour_by_name("blue"));
  EXPECT_LT(delta_e2000(crimson, red), delta_e2000(crimson, blue));
  EXPECT_LT(delta_e2000(crimson, red), 20.0);
}

}  // namespace
}  // namespace slv
