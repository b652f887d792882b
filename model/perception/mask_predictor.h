// The mask predictor: which parts of the camera image the two attention-point encoders (i-b) and
// (i-c) see. The paper proposes regions with MobileSAMv2 and ranks them against the instruction
// with CLIP; here the regions come from colour segmentation (perception/regions.h) and the ranking
// from the instruction's colour words (perception/colour_names.h):
//
//   1. Every colour word of the instruction, in the order mentioned, is looked up in the colour
//      table and compared with each region's mean colour by CIEDE2000 in CIELAB, lightness
//      counting half. A word takes the largest region within max_colour_distance of it that an
//      earlier word has not taken.
//   2. The first region taken feeds (i-b), the second (i-c); as in the paper, a single region
//      feeds both ("Lift the red cube" names one cube, so both encoders watch it). With
//      own_cube_only, an instruction with two colour words gives (i-b) the first word's cube and
//      (i-c) the second's, and a cube that is not seen (the base behind the carried cube) leaves
//      its encoder's mask empty instead of showing it the other cube. The words are counted, not
//      the colours: "the red cube, the red one" asks for two red cubes.
//   3. With no colour word that the table knows, the two largest regions are taken instead, and
//      the prediction says so. With colour words but no region near them (the cube hidden behind
//      the gripper), both masks are empty and the encoders see a black image.
//
// A masked image is the input image where its mask is set, black elsewhere; each mask is its
// regions grown by `grow` pixels, so the anti-aliased rim of a cube, which the segmentation leaves
// out, is kept. Masks a client sends replace the predicted ones (masked_images below).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "perception/colour_names.h"
#include "perception/image.h"
#include "perception/regions.h"

namespace slv {

struct MaskOptions {
  int image_size = 64;  // every input is resized to this square first
  RegionOptions regions;
  // CIEDE2000 with kL = 2: rendered cubes lay within 25.4 of their names, and 33 or more from the
  // names of the other cubes (docs/perception.md).
  double max_colour_distance = 28;
  int grow = 1;  // pixels
  // Step 2 above. Off, a Stack whose base is hidden shows the carried cube to both encoders, so
  // their points meet as if the cube were on the base (docs/perception.md).
  bool own_cube_only = false;
};

// The options as JSON (the bundle's "mask_predictor" entry and the prepared dataset's stamp),
// every field written but own_cube_only, which is written only when set, so that the stamps and
// bundles from before it read as they were; reading takes any subset of the fields over the
// defaults and throws std::invalid_argument naming an unknown field, a wrong type or a value out
// of range.
nlohmann::json mask_options_json(const MaskOptions& options);
MaskOptions parse_mask_options(const nlohmann::json& json);

// How the regions were chosen.
enum class MaskRule {
  NamedColours,    // two colour words, two regions
  SingleRegion,    // one region feeds both encoders
  OneCubeUnseen,   // own_cube_only, two colour words: one cube shown, the other encoder empty
  LargestRegions,  // no colour word known: the largest one or two regions
  NoRegion,        // nothing to show: both masks empty
};
const char* mask_rule_name(MaskRule rule);  // "named colours", "single region", ...

// A region with its grounding: the colour word it is nearest to, and how near.
struct RankedRegion {
  Region region;
  int mention = -1;            // index into MaskPrediction::mentions, -1 if none is near
  double colour_distance = 0;  // to the nearest word's colour (CIEDE2000, kL = 2)
  double score = 0;            // 1 - distance / 100, clipped to [0, 1]; 0 without colour words
};

struct MaskPrediction {
  Image image;                          // the input at image_size x image_size
  Image masked_b, masked_c;             // what encoders (i-b) and (i-c) see
  std::vector<uint8_t> mask_b, mask_c;  // image_size^2, 1 = shown
  std::vector<ColourMention> mentions;  // the instruction's colour words, in order
  std::vector<RankedRegion> regions;    // all proposals, best grounded first
  int region_b = -1, region_c = -1;     // indices into regions, -1 for none
  MaskRule rule = MaskRule::NoRegion;
};

// Throws std::invalid_argument for a malformed image.
MaskPrediction predict_masks(const Image& image, const std::string& instruction,
                             const MaskOptions& options = {});

// The masked image for a given mask (image width * height values, non-zero = shown); throws
// std::invalid_argument if the sizes differ.
Image apply_mask(const Image& image, const std::vector<uint8_t>& mask);

}  // namespace slv
