// Contact sheets: the tiles are the frames scaled up pixel for pixel, in rows,
// with the last frame always shown; bad input is refused.
#include <gtest/gtest.h>

#include "contact_sheet.h"

namespace slv::sim {
namespace {

// A 4x3 frame whose every pixel is (value, x, y).
Image frame(uint8_t value) {
  Image image{4, 3, std::vector<uint8_t>(4 * 3 * 3)};
  for (int y = 0; y < 3; ++y)
    for (int x = 0; x < 4; ++x) {
      uint8_t* p = &image.rgb[size_t(3 * (y * 4 + x))];
      p[0] = value, p[1] = uint8_t(x), p[2] = uint8_t(y);
    }
  return image;
}

const uint8_t* pixel(const Image& image, int x, int y) {
  return &image.rgb[size_t(3 * (y * image.width + x))];
}

TEST(ContactSheet, TilesAreTheFramesScaledUpInRows) {
  std::vector<Image> frames;
  for (int i = 0; i < 7; ++i) frames.push_back(frame(uint8_t(100 + i)));
  SheetOptions o;
  o.every = 3, o.columns = 2, o.scale = 3;
  const Image sheet = contact_sheet(frames, o);  // frames 0, 3, 6: two rows of two columns
  const int tile_w = 12, tile_h = 9, gap = 2, label = 14;
  EXPECT_EQ(sheet.width, 2 * (tile_w + gap) + gap);
  EXPECT_EQ(sheet.height, 2 * (tile_h + label + gap) + gap);
  ASSERT_EQ(sheet.rgb.size(), size_t(3) * sheet.width * sheet.height);
  const auto tile_origin = [&](int k) {
    return std::pair{gap + (k % 2) * (tile_w + gap), gap + (k / 2) * (tile_h + label + gap)};
  };
  const int shown[] = {0, 3, 6};
  for (int k = 0; k < 3; ++k) {
    const auto [x0, y0] = tile_origin(k);
    for (int y = 0; y < tile_h; ++y)
      for (int x = 0; x < tile_w; ++x) {
        const uint8_t* p = pixel(sheet, x0 + x, y0 + y);
        ASSERT_EQ(p[0], 100 + shown[k]) << "tile " << k;
        ASSERT_EQ(p[1], x / 3);
        ASSERT_EQ(p[2], y / 3);
      }
  }
}

TEST(ContactSheet, TheLastFrameIsAlwaysShown) {
  std::vector<Image> frames;
  for (int i = 0; i < 5; ++i) frames.push_back(frame(uint8_t(i)));
  SheetOptions o;
  o.every = 3, o.columns = 10, o.scale = 1;
  const Image sheet = contact_sheet(frames, o);  // frames 0, 3 and 4
  EXPECT_EQ(sheet.width, 3 * (4 + 2) + 2);
  EXPECT_EQ(pixel(sheet, 2 + 2 * 6, 2)[0], 4);
}

TEST(ContactSheet, ATitleAddsALineAbove) {
  SheetOptions o;
  o.scale = 1;
  const int plain = contact_sheet({frame(1)}, o).height;
  o.title = "lift-0";
  EXPECT_EQ(contact_sheet({frame(1)}, o).height, plain + 20);
}

TEST(ContactSheet, RefusesBadInput) {
  SheetOptions o;
  EXPECT_THROW(contact_sheet({}, o), std::invalid_argument);
  Image other = frame(0);
  other.width = 3;
  EXPECT_THROW(contact_sheet({frame(0), other}, o), std::invalid_argument);
  o.scale = 0;
  EXPECT_THROW(contact_sheet({frame(0)}, o), std::invalid_argument);
  o.scale = 2, o.every = 0;
  EXPECT_THROW(contact_sheet({frame(0)}, o), std::invalid_argument);
}

}  // namespace
}  // namespace slv::sim
