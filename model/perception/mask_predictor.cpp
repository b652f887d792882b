#include "perception/mask_predictor.h"

#include <algorithm>
#include <limits>
#include <stdexcept>

namespace slv {
namespace {

// The mask of a region grown by `grow` pixels in every direction (a square structuring element).
std::vector<uint8_t> grown(const std::vector<uint8_t>& mask, int size, int grow) {
  if (grow <= 0) return mask;
  std::vector<uint8_t> out(mask.size(), 0);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      if (!mask[size_t(y * size + x)]) continue;
      for (int yy = std::max(0, y - grow); yy <= std::min(size - 1, y + grow); ++yy)
        for (int xx = std::max(0, x - grow); xx <= std::min(size - 1, x + grow); ++xx)
          out[size_t(yy * size + xx)] = 1;
    }
  }
  return out;
}

// The shaded sides of a cube differ from its name mostly in lightness, so lightness counts half
// (CIEDE2000's kL = 2, as in textile matching): rendered cubes then lie within about 25 of
// their colour's name and at least 33 from the other cubes' names.
constexpr double kLightnessWeight = 2;

double colour_distance(const Region& r, const Srgb8& word) {
  return delta_e2000(srgb_to_lab(r.mean_rgb[0] / 255, r.mean_rgb[1] / 255, r.mean_rgb[2] / 255),
                     srgb_to_lab(word), kLightnessWeight);
}

}  // namespace

namespace {

constexpr char kOwnCubeOnly[] = "own_cube_only";

// One numeric field of the options: its JSON name, where it lives and its valid range.
struct OptionField {
  const char* name;
  double lo, hi;
  double MaskOptions::*real;
  int MaskOptions::*integer;
  double RegionOptions::*region_real;
  int RegionOptions::*region_integer;
};

const std::vector<OptionField>& option_fields() {
  static const std::vector<OptionField> fields = {
      {"image_size", 8, 1024, nullptr, &MaskOptions::image_size, nullptr, nullptr},
      {"min_saturation", 0, 1, nullptr, nullptr, &RegionOptions::min_saturation, nullptr},
      {"min_value", 0, 1, nullptr, nullptr, &RegionOptions::min_value, nullptr},
      {"hue_tolerance", 0, 180, nullptr, nullptr, &RegionOptions::hue_tolerance, nullptr},
      {"min_pixels", 1, 1 << 20, nullptr, nullptr, nullptr, &RegionOptions::min_pixels},
      {"max_area_fraction", 0, 1, nullptr, nullptr, &RegionOptions::max_area_fraction, nullptr},
      {"max_colour_distance", 0, 200, &MaskOptions::max_colour_distance, nullptr, nullptr, nullptr},
      {"grow", 0, 16, nullptr, &MaskOptions::grow, nullptr, nullptr},
  };
  return fields;
}

}  // namespace

nlohmann::json mask_options_json(const MaskOptions& o) {
  nlohmann::json out = nlohmann::json::object();
  for (const OptionField& f : option_fields()) {
    if (f.real) out[f.name] = o.*f.real;
    if (f.integer) out[f.name] = o.*f.integer;
    if (f.region_real) out[f.name] = o.regions.*f.region_real;
    if (f.region_integer) out[f.name] = o.regions.*f.region_integer;
  }
  if (o.own_cube_only) out[kOwnCubeOnly] = true;
  return out;
}

MaskOptions parse_mask_options(const nlohmann::json& json) {
  if (!json.is_object()) throw std::invalid_argument("mask options must be a JSON object");
  MaskOptions o;
  for (const auto& item : json.items()) {
    const std::string& key = item.key();
    const nlohmann::json& value = item.value();
    if (key == kOwnCubeOnly) {
      if (!value.is_boolean())
        throw std::invalid_argument(std::string("mask options: ") + kOwnCubeOnly +
                                    " must be true or false");
      o.own_cube_only = value.get<bool>();
      continue;
    }
    const auto& fields = option_fields();
    const auto f = std::find_if(fields.begin(), fields.end(),
                                [&](const OptionField& f) { return key == f.name; });
    if (f == fields.end())
      throw std::invalid_argument("mask options: unknown field \"" + key + "\"");
    const bool integer = f->integer || f->region_integer;
    if (!value.is_number() || (integer && !value.is_number_integer()))
      throw std::invalid_argument("mask options: " + key + " must be " +
                                  (integer ? "an integer" : "a number"));
    const double v = value.get<double>();
    if (!(v >= f->lo && v <= f->hi))
      throw std::invalid_argument("mask options: " + key + " must lie in [" +
                                  std::to_string(f->lo) + ", " + std::to_string(f->hi) + "]");
    if (f->real) o.*f->real = v;
    if (f->integer) o.*f->integer = int(v);
    if (f->region_real) o.regions.*f->region_real = v;
    if (f->region_integer) o.regions.*f->region_integer = int(v);
  }
  return o;
}

const char* mask_rule_name(MaskRule rule) {
  switch (rule) {
    case MaskRule::NamedColours:
      return "named colours";
    case MaskRule::SingleRegion:
      return "single region";
    case MaskRule::OneCubeUnseen:
      return "one cube unseen";
    case MaskRule::LargestRegions:
      return "largest regions";
    case MaskRule::NoRegion:
      return "no region";
  }
  return "unknown";
}

Image apply_mask(const Image& image, const std::vector<uint8_t>& mask) {
  if (mask.size() != size_t(image.width) * image.height || image.rgb.size() != 3 * mask.size())
    throw std::invalid_argument("apply_mask: the mask and the image differ in size");
  Image out{image.width, image.height, std::vector<uint8_t>(image.rgb.size(), 0)};
  for (size_t i = 0; i < mask.size(); ++i) {
    if (!mask[i]) continue;
    for (size_t c = 0; c < 3; ++c) out.rgb[3 * i + c] = image.rgb[3 * i + c];
  }
  return out;
}

MaskPrediction predict_masks(const Image& input, const std::string& instruction,
                             const MaskOptions& o) {
  MaskPrediction p;
  p.image = resize_image(input, o.image_size, o.image_size);
  p.mentions = find_colour_words(instruction);
  std::vector<Region> regions = propose_regions(p.image, o.regions);

  // Each region's nearest colour word; then, word by word in mentioned order, the largest region
  // near the word that no earlier word took (the largest, not the nearest: a few rim pixels of a
  // cube can match its name as well as the cube does).
  std::vector<RankedRegion> ranked;
  std::vector<std::vector<double>> distance;  // [region][mention]
  for (Region& r : regions) {
    RankedRegion rr{std::move(r), -1, std::numeric_limits<double>::infinity(), 0};
    std::vector<double>& d = distance.emplace_back();
    for (size_t m = 0; m < p.mentions.size(); ++m) {
      d.push_back(colour_distance(rr.region, p.mentions[m].srgb));
      if (d[m] < rr.colour_distance) rr.colour_distance = d[m], rr.mention = int(m);
    }
    if (rr.mention >= 0) {
      rr.score = std::clamp(1 - rr.colour_distance / 100, 0.0, 1.0);
      if (rr.colour_distance > o.max_colour_distance) rr.mention = -1;
    } else {
      rr.colour_distance = 0;
    }
    ranked.push_back(std::move(rr));
  }
  std::vector<size_t> chosen;
  const auto taken = [&](size_t i) {
    return std::find(chosen.begin(), chosen.end(), i) != chosen.end();
  };
  std::vector<int> by_word;  // the region the first two colour words took, -1 for none
  for (size_t m = 0; m < p.mentions.size() && chosen.size() < 2; ++m) {
    int found = -1;
    for (size_t i = 0; i < ranked.size(); ++i) {  // largest first
      if (!taken(i) && distance[i][m] <= o.max_colour_distance) {
        chosen.push_back(i);
        found = int(i);
        break;
      }
    }
    if (m < 2) by_word.push_back(found);
  }
  // Each encoder its own word's cube or nothing (MaskOptions::own_cube_only).
  const bool own = o.own_cube_only && by_word.size() == 2;
  if (own) {
    chosen.clear();
    for (int r : by_word)
      if (r >= 0) chosen.push_back(size_t(r));
  }
  if (p.mentions.empty()) {
    // Regions come largest first.
    for (size_t i = 0; i < std::min<size_t>(2, ranked.size()); ++i) chosen.push_back(i);
  }

  // Best grounded first: the chosen ones in encoder order, then the others by score.
  std::vector<size_t> others;
  for (size_t i = 0; i < ranked.size(); ++i)
    if (!taken(i)) others.push_back(i);
  std::stable_sort(others.begin(), others.end(),
                   [&](size_t a, size_t b) { return ranked[a].score > ranked[b].score; });
  for (size_t i : chosen) p.regions.push_back(std::move(ranked[i]));
  for (size_t i : others) p.regions.push_back(std::move(ranked[i]));

  const size_t pixels = size_t(o.image_size) * o.image_size;
  p.mask_b.assign(pixels, 0);
  p.mask_c.assign(pixels, 0);
  if (own) {
    p.region_b = by_word[0] >= 0 ? 0 : -1;
    p.region_c = by_word[1] >= 0 ? p.region_b + 1 : -1;
  } else if (!chosen.empty()) {
    p.region_b = 0;
    p.region_c = chosen.size() > 1 ? 1 : 0;
  }
  if (p.region_b >= 0)
    p.mask_b = grown(p.regions[size_t(p.region_b)].region.mask, o.image_size, o.grow);
  if (p.region_c >= 0)
    p.mask_c = grown(p.regions[size_t(p.region_c)].region.mask, o.image_size, o.grow);
  p.rule = chosen.empty()       ? MaskRule::NoRegion
           : p.mentions.empty() ? MaskRule::LargestRegions
           : chosen.size() == 2 ? MaskRule::NamedColours
           : own                ? MaskRule::OneCubeUnseen
                                : MaskRule::SingleRegion;
  p.masked_b = apply_mask(p.image, p.mask_b);
  p.masked_c = apply_mask(p.image, p.mask_c);
  return p;
}

}  // namespace slv
