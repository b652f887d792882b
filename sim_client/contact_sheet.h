// A contact sheet: the frames of an episode side by side in rows, each scaled
// up (nearest neighbour, so the model's 64x64 pixels stay visible) and marked
// with its control step, under a title line. `slv-sim show` writes one of a
// recorded demonstration, `slv-sim run --sheets` one per episode.
#pragma once

#include <string>
#include <vector>

#include "perception/mask_predictor.h"
#include "renderer.h"

namespace slv::sim {

struct SheetOptions {
  int every = 5;     // every n-th frame (0.5 s at 10 Hz); the last frame always
  int columns = 10;  // tiles per row
  int scale = 2;     // each pixel as scale x scale
  std::string title;
  std::vector<std::string> labels;  // one per frame in place of the frame numbers, if given
};

// Throws std::invalid_argument for no frames, frames of different sizes,
// labels that are not one per frame, or options out of range (every, columns
// 1..1000, scale 1..16).
Image contact_sheet(const std::vector<Image>& frames, const SheetOptions& options);

// What the mask predictor made of an image (`slv-sim masks`): the image, the
// region proposals (each in its mean colour, the chosen ones bright, the
// others dimmed), and what encoders (i-b) and (i-c) see, in one row.
Image mask_sheet(const MaskPrediction& prediction, int scale, const std::string& title);

}  // namespace slv::sim
