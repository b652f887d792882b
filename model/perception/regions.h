// Region proposals: the coloured objects of a camera image, without any learned model.
//
// A pixel is a candidate when it is saturated and not dark (HSV saturation and value above
// thresholds): the cubes are; the beige table (saturation about 0.2), the white and grey robot,
// the black fingers and the shadows are not. Candidates are joined into regions with their
// 4-neighbours of similar hue, so two cubes of different colours that touch (one stacked on the
// other) stay two regions; OpenCV's connected components cannot join by colour, hence the
// union-find here. Regions smaller than a few pixels (noise, the anti-aliased rim of a cube) or
// larger than a fraction of the image (a coloured background) are dropped.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "perception/image.h"

namespace slv {

struct RegionOptions {
  double min_saturation = 0.35;  // HSV, 0..1
  double min_value = 0.15;       // HSV, 0..1
  double hue_tolerance = 20;     // degrees between neighbours of one region
  int min_pixels = 3;
  double max_area_fraction = 0.25;
};

struct Region {
  int pixels = 0;
  double x = 0, y = 0;  // centroid in pixels (column, row), pixel centres at +0.5
  int left = 0, top = 0, right = 0, bottom = 0;  // bounding box, inclusive
  std::array<double, 3> mean_rgb{};              // 0..255
  std::vector<uint8_t> mask;                     // width * height, 1 inside
};

// The regions of `image`, largest first. Throws std::invalid_argument for a malformed image.
std::vector<Region> propose_regions(const Image& image, const RegionOptions& options = {});

}  // namespace slv
