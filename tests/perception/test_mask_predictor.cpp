// The mask predictor on drawn scenes: which region feeds which encoder for each kind of
// instruction (one colour, two colours in order, colour synonyms, no colour word, a colour that
// is not there, with and without own_cube_only), that the table, the robot and shadows are no
// regions, that touching cubes of two colours stay two regions, and that any image size is
// accepted.
#include <gtest/gtest.h>

#include "perception/mask_predictor.h"

namespace slv {
namespace {

constexpr uint8_t kTable[3] = {230, 210, 180};

struct Square {
  int x, y, size;
  std::array<uint8_t, 3> rgb;
};

// A 64x64 table with a grey robot arm, a white hand and a shadow, plus the given squares.
Image scene(const std::vector<Square>& squares, int size = 64) {
  Image image{size, size, std::vector<uint8_t>(size_t(3) * size * size)};
  const auto fill = [&](int x0, int y0, int w, int h, std::array<uint8_t, 3> rgb) {
    for (int y = y0; y < y0 + h; ++y)
      for (int x = x0; x < x0 + w; ++x)
        for (int c = 0; c < 3; ++c) image.rgb[size_t(3 * (y * size + x) + c)] = rgb[size_t(c)];
  };
  fill(0, 0, size, size, {kTable[0], kTable[1], kTable[2]});
  const int s = size / 64;
  fill(28 * s, 0, 8 * s, 30 * s, {128, 128, 130});       // the arm
  fill(26 * s, 30 * s, 12 * s, 5 * s, {240, 240, 240});  // the hand
  fill(30 * s, 35 * s, 4 * s, 20 * s, {150, 136, 116});  // its shadow on the table
  for (const Square& q : squares) fill(q.x * s, q.y * s, q.size * s, q.size * s, q.rgb);
  return image;
}

const Square kRed{10, 40, 5, {200, 50, 40}}, kGreen{30, 56, 4, {50, 160, 50}},
    kBlue{50, 40, 4, {40, 70, 210}};

// The region a mask shows, as the colour of its pixels in the original image.
bool shows(const std::vector<uint8_t>& mask, const Square& q) {
  const int inside = q.x + q.size / 2, middle = q.y + q.size / 2;
  return mask[size_t(middle * 64 + inside)] == 1;
}

TEST(MaskPredictor, OneColourFeedsBothEncodersWithTheSameRegion) {
  const MaskPrediction p = predict_masks(scene({kRed, kGreen, kBlue}), "Lift the red cube");
  EXPECT_EQ(p.rule, MaskRule::SingleRegion);
  ASSERT_EQ(p.mentions.size(), 1u);
  EXPECT_TRUE(shows(p.mask_b, kRed));
  EXPECT_EQ(p.mask_b, p.mask_c);
  EXPECT_FALSE(shows(p.mask_b, kGreen));
  EXPECT_FALSE(shows(p.mask_b, kBlue));
  EXPECT_EQ(p.regions.size(), 3u);
  EXPECT_EQ(p.region_b, 0);
  EXPECT_EQ(p.region_c, 0);
  EXPECT_GT(p.regions[0].score, p.regions[1].score);
}

TEST(MaskPredictor, TwoColoursGoToTheEncodersInTheOrderMentioned) {
  const Image image = scene({kRed, kGreen, kBlue});
  const MaskPrediction p = predict_masks(image, "Stack the blue cube to the green");
  EXPECT_EQ(p.rule, MaskRule::NamedColours);
  EXPECT_TRUE(shows(p.mask_b, kBlue));
  EXPECT_TRUE(shows(p.mask_c, kGreen));
  const MaskPrediction q = predict_masks(image, "Stack the green cube to the blue");
  EXPECT_TRUE(shows(q.mask_b, kGreen));
  EXPECT_TRUE(shows(q.mask_c, kBlue));
}

TEST(MaskPredictor, ColourSynonymsResolveToTheRightCubes) {
  const Image image = scene({kRed, kGreen, kBlue});
  const MaskPrediction p = predict_masks(image, "Could you put the navy block on the lime one?");
  EXPECT_TRUE(shows(p.mask_b, kBlue));
  EXPECT_TRUE(shows(p.mask_c, kGreen));
  const MaskPrediction q = predict_masks(image, "Carefully raise the crimson box");
  EXPECT_TRUE(shows(q.mask_b, kRed));
  EXPECT_EQ(q.rule, MaskRule::SingleRegion);
}

TEST(MaskPredictor, WithoutAColourWordTheLargestRegionsAreShown) {
  const MaskPrediction p = predict_masks(scene({kRed, kGreen, kBlue}), "Lift the cube");
  EXPECT_EQ(p.rule, MaskRule::LargestRegions);
  EXPECT_TRUE(shows(p.mask_b, kRed));  // 5x5, the others 4x4
  EXPECT_FALSE(shows(p.mask_c, kRed));
}

TEST(MaskPredictor, AColourThatIsNotThereShowsNothing) {
  const MaskPrediction p = predict_masks(scene({kRed, kGreen, kBlue}), "Lift the orange cube");
  EXPECT_EQ(p.rule, MaskRule::NoRegion);
  EXPECT_EQ(p.region_b, -1);
  EXPECT_TRUE(
      std::all_of(p.masked_b.rgb.begin(), p.masked_b.rgb.end(), [](uint8_t v) { return v == 0; }));
  EXPECT_EQ(p.regions.size(), 3u) << "the proposals are still reported";
}

TEST(MaskPredictor, OwnCubeOnlyLeavesTheEncoderOfAnUnseenCubeEmpty) {
  const Image image = scene({kRed, kGreen});  // no blue cube in sight
  const auto empty = [](const std::vector<uint8_t>& mask) {
    return std::all_of(mask.begin(), mask.end(), [](uint8_t v) { return v == 0; });
  };
  MaskOptions own;
  own.own_cube_only = true;

  // By default the one cube seen feeds both encoders, as for a one-colour instruction.
  const MaskPrediction shared = predict_masks(image, "Put the red cube on the blue one");
  EXPECT_EQ(shared.rule, MaskRule::SingleRegion);
  EXPECT_TRUE(shows(shared.mask_c, kRed));
  // With own_cube_only the base's encoder sees nothing while the base is not seen ...
  const MaskPrediction base_unseen = predict_masks(image, "Put the red cube on the blue one", own);
  EXPECT_EQ(base_unseen.rule, MaskRule::OneCubeUnseen);
  EXPECT_STREQ(mask_rule_name(base_unseen.rule), "one cube unseen");
  EXPECT_TRUE(shows(base_unseen.mask_b, kRed));
  EXPECT_EQ(base_unseen.region_b, 0);
  EXPECT_EQ(base_unseen.region_c, -1);
  EXPECT_TRUE(empty(base_unseen.mask_c));
  EXPECT_TRUE(empty(base_unseen.masked_c.rgb));
  // ... and the moved cube's while it is not: the base stays with (i-c), where the default
  // moves it to (i-b).
  EXPECT_TRUE(shows(predict_masks(image, "Put the blue cube on the red one").mask_b, kRed));
  const MaskPrediction cube_unseen = predict_masks(image, "Put the blue cube on the red one", own);
  EXPECT_EQ(cube_unseen.rule, MaskRule::OneCubeUnseen);
  EXPECT_EQ(cube_unseen.region_b, -1);
  EXPECT_EQ(cube_unseen.region_c, 0);
  EXPECT_TRUE(empty(cube_unseen.mask_b));
  EXPECT_TRUE(shows(cube_unseen.mask_c, kRed));
  // Both seen, or one colour named: as without the option.
  const MaskPrediction both = predict_masks(image, "Put the red cube on the green one", own);
  EXPECT_EQ(both.rule, MaskRule::NamedColours);
  EXPECT_TRUE(shows(both.mask_b, kRed));
  EXPECT_TRUE(shows(both.mask_c, kGreen));
  const MaskPrediction one = predict_masks(image, "Lift the green cube", own);
  EXPECT_EQ(one.rule, MaskRule::SingleRegion);
  EXPECT_EQ(one.mask_b, one.mask_c);
  EXPECT_EQ(predict_masks(image, "Put the blue cube on the orange one", own).rule,
            MaskRule::NoRegion);
}

TEST(MaskPredictor, TableRobotAndShadowsAreNoRegions) {
  EXPECT_TRUE(propose_regions(scene({})).empty());
  EXPECT_EQ(predict_masks(scene({}), "Lift the red cube").rule, MaskRule::NoRegion);
}

TEST(MaskPredictor, TouchingCubesOfTwoColoursStayTwoRegions) {
  const Square top{30, 20, 4, {200, 50, 40}}, bottom{30, 24, 4, {50, 160, 50}};
  const std::vector<Region> regions = propose_regions(scene({top, bottom}));
  ASSERT_EQ(regions.size(), 2u);
  EXPECT_EQ(regions[0].pixels, 16);
  EXPECT_EQ(regions[1].pixels, 16);
  const MaskPrediction p = predict_masks(scene({top, bottom}), "Stack the red cube to the green");
  EXPECT_TRUE(shows(p.mask_b, top));
  EXPECT_TRUE(shows(p.mask_c, bottom));
  EXPECT_FALSE(shows(p.mask_b, bottom));
}

TEST(MaskPredictor, MaskedImagesKeepTheCubeAndItsRimAndBlackOutTheRest) {
  const Image image = scene({kRed, kGreen, kBlue});
  const MaskPrediction p = predict_masks(image, "Lift the red cube");
  int shown = 0;
  for (size_t i = 0; i < p.mask_b.size(); ++i) {
    const uint8_t* out = &p.masked_b.rgb[3 * i];
    if (p.mask_b[i]) {
      ++shown;
      EXPECT_EQ(out[0], image.rgb[3 * i]);
    } else {
      EXPECT_EQ(out[0] | out[1] | out[2], 0);
    }
  }
  EXPECT_EQ(shown, 7 * 7) << "the 5x5 square grown by one pixel";
}

TEST(MaskPredictor, AnyImageSizeIsResizedFirst) {
  const MaskPrediction p = predict_masks(scene({kRed, kGreen, kBlue}, 256), "Roll the blue cube");
  EXPECT_EQ(p.image.width, 64);
  EXPECT_EQ(p.masked_b.width, 64);
  EXPECT_TRUE(shows(p.mask_b, kBlue));
  EXPECT_NEAR(p.regions[0].region.x, kBlue.x + kBlue.size / 2.0, 0.6);
}

TEST(MaskOptions, RoundTripThroughJsonAndStrictReading) {
  MaskOptions o;
  o.grow = 3;
  o.max_colour_distance = 12.5;
  o.regions.min_pixels = 7;
  const MaskOptions back = parse_mask_options(mask_options_json(o));
  EXPECT_EQ(back.grow, 3);
  EXPECT_EQ(back.max_colour_distance, 12.5);
  EXPECT_EQ(back.regions.min_pixels, 7);
  EXPECT_EQ(mask_options_json(back), mask_options_json(o));
  EXPECT_EQ(mask_options_json(parse_mask_options(nlohmann::json::object())),
            mask_options_json(MaskOptions{}));
  // own_cube_only is written only when set, so options from before it compare equal.
  EXPECT_FALSE(mask_options_json(o).contains("own_cube_only"));
  o.own_cube_only = true;
  EXPECT_EQ(mask_options_json(o)["own_cube_only"], true);
  EXPECT_TRUE(parse_mask_options(mask_options_json(o)).own_cube_only);
  EXPECT_FALSE(parse_mask_options({{"own_cube_only", false}}).own_cube_only);
  const auto error = [](const nlohmann::json& j) -> std::string {
    try {
      parse_mask_options(j);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "(parsed)";
  };
  EXPECT_EQ(error({{"colour", 1}}), "mask options: unknown field \"colour\"");
  EXPECT_EQ(error({{"grow", 1.5}}), "mask options: grow must be an integer");
  EXPECT_EQ(error({{"min_value", "high"}}), "mask options: min_value must be a number");
  EXPECT_EQ(error({{"own_cube_only", 1}}), "mask options: own_cube_only must be true or false");
  EXPECT_NE(error({{"image_size", 4}}).find("image_size must lie in"), std::string::npos);
  EXPECT_NE(error({{"min_saturation", 1.5}}).find("must lie in"), std::string::npos);
  EXPECT_EQ(error(nlohmann::json::array()), "mask options must be a JSON object");
}

TEST(MaskPredictor, ApplyMaskRefusesAMaskOfAnotherSize) {
  EXPECT_THROW(apply_mask(scene({}), std::vector<uint8_t>(63 * 64)), std::invalid_argument);
  EXPECT_THROW(predict_masks(Image{2, 2, {}}, "Lift the red cube"), std::invalid_argument);
}

}  // namespace
}  // namespace slv
