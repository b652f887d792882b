// libFuzzer target for the instruction side of the mask predictor: any bytes as an instruction
// (colour-word search, then grounding on a fixed scene of three coloured squares). Nothing may
// throw; the mentions must lie inside the text, in order, and the masks must have the image's size.
#include <string>

#include "perception/mask_predictor.h"

namespace {

slv::Image three_squares() {
  slv::Image image{64, 64, std::vector<uint8_t>(64 * 64 * 3, 200)};
  const uint8_t colours[3][3] = {{200, 50, 40}, {50, 160, 50}, {40, 70, 210}};
  for (int k = 0; k < 3; ++k)
    for (int y = 30; y < 35; ++y)
      for (int x = 10 + 20 * k; x < 15 + 20 * k; ++x)
        for (int c = 0; c < 3; ++c) image.rgb[size_t(3 * (y * 64 + x) + c)] = colours[k][c];
  return image;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const slv::Image image = three_squares();
  const std::string text(reinterpret_cast<const char*>(data), size);
  const slv::MaskPrediction p = slv::predict_masks(image, text);
  size_t last_end = 0;
  for (const slv::ColourMention& m : p.mentions) {
    if (m.begin < last_end || m.end <= m.begin || m.end > size) __builtin_trap();
    last_end = m.end;
  }
  if (p.mask_b.size() != 64 * 64 || p.masked_c.rgb.size() != 64 * 64 * 3) __builtin_trap();
  return 0;
}
