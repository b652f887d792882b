// The codecs behind decode_image and encode_png (perception/image.h): whole PNG or JPEG bytes to
// 8-bit RGB, and RGB to PNG. decode_image checks the header's size against the pixel limit first;
// these only decode.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "perception/image.h"

namespace slv::codecs {

// Grey, palette, 16-bit and alpha images come out as 8-bit RGB. Throws ImageError with the
// library's message for damaged data; a JPEG that decodes only with warnings (data ending early,
// a damaged marker) and a CMYK JPEG are errors too. EXIF orientation is not applied.
Image decode_png(const uint8_t* data, size_t size);
Image decode_jpeg(const uint8_t* data, size_t size);

// Throws std::runtime_error if libpng fails (out of memory).
std::vector<uint8_t> encode_png(const Image& image);

}  // namespace slv::codecs
