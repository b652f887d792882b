// 8-bit RGB images: what the camera gives, what clients send and what the mask predictor reads.
// Decoding and encoding go through libpng and libjpeg-turbo (perception/image_codecs.h), resizing
// through OpenCV.
#pragma once

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "autodiff/tensor.h"

namespace slv {

// Rows top first, pixels interleaved R, G, B (3 * width * height bytes).
struct Image {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;
};

// A file or buffer that is not a readable image within the limits.
class ImageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Decodes PNG or JPEG bytes. The size is read from the header first, and an image of more than
// `max_pixels` is refused before any pixel is decoded (a decompression bomb is a small file).
// Throws ImageError for anything else: empty or unknown bytes, a damaged stream.
Image decode_image(const uint8_t* data, size_t size, size_t max_pixels = 4096 * 4096);
Image read_image(const std::string& path, size_t max_pixels = 4096 * 4096);

// PNG bytes of `image` (for sending it). Throws std::invalid_argument for a malformed image.
std::vector<uint8_t> encode_png(const Image& image);

// Writes `image` as a PNG file. Throws std::invalid_argument if the pixel buffer does not match
// the size or `path` does not end in ".png", std::runtime_error if the file cannot be written.
void write_png(const Image& image, const std::string& path);

// Area-averaged resize (nearest neighbour's aliasing would make cubes flicker); the same image when
// the size already matches. Throws std::invalid_argument for a malformed image or size.
Image resize_image(const Image& image, int width, int height);

// Frames as stored in a demonstration: a [T, H, W, 3] tensor of values 0..255, rows top first.
// frames_tensor throws std::invalid_argument for frames of different sizes.
Tensor frames_tensor(const std::vector<Image>& frames);
Image tensor_frame(const Tensor& frames, Index f);

}  // namespace slv
