// A contact sheet: the frames of an episode side by side in rows, each scaled
// up (nearest neighbour, so the model's 64x64 pixels stay visible) and marked
// with its control step, under a title line. `slv-sim show` writes one of a
// recorded demonstration, `slv-sim run --sheets` one per episode.
#pragma once

#include <string>
#include <vector>

#include "renderer.h"

namespace slv::sim {

struct SheetOptions {
  int every = 5;     // every n-th frame (0.5 s at 10 Hz); the last frame always
  int columns = 10;  // tiles per row
  int scale = 2;     // each pixel as scale x scale
  std::string title;
};

// Throws std::invalid_argument for no frames, frames of different sizes or
// options out of range (every, columns 1..1000, scale 1..16).
Image contact_sheet(const std::vector<Image>& frames, const SheetOptions& options);

}  // namespace slv::sim
