// libFuzzer target for image decoding (PNG and JPEG headers, then libpng and libjpeg-turbo) under a
// small pixel limit, as a server applies it. Rejecting an input with ImageError is the expected
// outcome for garbage; any other exception, crash or sanitizer report is a bug. What decodes must
// have the size its header promised, within the limit.
#include "perception/image.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  constexpr size_t kMaxPixels = 512 * 512;
  try {
    const slv::Image image = slv::decode_image(data, size, kMaxPixels);
    if (image.width < 1 || image.height < 1 ||
        size_t(image.width) * size_t(image.height) > kMaxPixels ||
        image.rgb.size() != 3 * size_t(image.width) * size_t(image.height))
      __builtin_trap();
  } catch (const slv::ImageError&) {
  }
  return 0;
}
