#include "perception/image.h"

#include <algorithm>
#include <cctype>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "io/files.h"
#include "perception/image_codecs.h"

namespace slv {
namespace {

struct Size {
  uint64_t width = 0, height = 0;
};

uint32_t big_endian(const uint8_t* p, int bytes) {
  uint32_t v = 0;
  for (int i = 0; i < bytes; ++i) v = v << 8 | p[i];
  return v;
}

// PNG: the 8-byte signature, then the IHDR chunk with width and height.
bool png_size(const uint8_t* d, size_t n, Size& out) {
  static const uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n < 24 || !std::equal(kSignature, kSignature + 8, d)) return false;
  if (!std::equal(d + 12, d + 16, reinterpret_cast<const uint8_t*>("IHDR")))
    throw ImageError("PNG without an IHDR chunk first");
  out = {big_endian(d + 16, 4), big_endian(d + 20, 4)};
  return true;
}

// JPEG: walk the marker segments up to the first start-of-frame, which holds the size.
bool jpeg_size(const uint8_t* d, size_t n, Size& out) {
  if (n < 4 || d[0] != 0xff || d[1] != 0xd8) return false;
  size_t i = 2;
  while (i + 4 <= n) {
    if (d[i] != 0xff) throw ImageError("JPEG marker expected at byte " + std::to_string(i));
    const uint8_t marker = d[i + 1];
    if (marker == 0xff) {  // fill byte
      ++i;
      continue;
    }
    const size_t length = big_endian(d + i + 2, 2);
    const bool frame =
        marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
    if (frame) {
      if (i + 9 > n || length < 7) break;
      out = {big_endian(d + i + 7, 2), big_endian(d + i + 5, 2)};
      return true;
    }
    if (length < 2) throw ImageError("JPEG segment of length " + std::to_string(length));
    i += 2 + length;
  }
  throw ImageError("JPEG without a frame header");
}

void check_image(const Image& image, const char* who) {
  if (image.width < 1 || image.height < 1 ||
      image.rgb.size() != 3 * static_cast<size_t>(image.width) * image.height) {
    throw std::invalid_argument(std::string(who) + ": pixel buffer does not match " +
                                std::to_string(image.width) + "x" + std::to_string(image.height));
  }
}

}  // namespace

Image decode_image(const uint8_t* data, size_t size, size_t max_pixels) {
  if (size == 0) throw ImageError("empty image");
  Size s;
  const bool png = png_size(data, size, s);
  if (!png && !jpeg_size(data, size, s)) throw ImageError("not a PNG or JPEG image");
  if (s.width == 0 || s.height == 0) throw ImageError("image of size 0");
  if (s.width * s.height > max_pixels)
    throw ImageError("image of " + std::to_string(s.width) + "x" + std::to_string(s.height) +
                     " pixels exceeds the limit of " + std::to_string(max_pixels));
  Image image = png ? codecs::decode_png(data, size) : codecs::decode_jpeg(data, size);
  if (uint64_t(image.width) != s.width || uint64_t(image.height) != s.height)
    throw ImageError("image size differs from its header");
  return image;
}

Image read_image(const std::string& path, size_t max_pixels) {
  std::string bytes;
  try {
    bytes = read_file_bytes(path);
  } catch (const std::runtime_error& e) {
    throw ImageError(e.what());
  }
  try {
    return decode_image(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), max_pixels);
  } catch (const ImageError& e) {
    throw ImageError(path + ": " + e.what());
  }
}

std::vector<uint8_t> encode_png(const Image& image) {
  check_image(image, "encode_png");
  return codecs::encode_png(image);
}

void write_png(const Image& image, const std::string& path) {
  check_image(image, "write_png");
  std::string extension = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  if (extension != ".png") throw std::invalid_argument("write_png: path must end in .png: " + path);
  const std::vector<uint8_t> bytes = encode_png(image);
  write_file_bytes(path, bytes.data(), bytes.size());
}

Image resize_image(const Image& image, int width, int height) {
  check_image(image, "resize_image");
  if (width < 1 || height < 1) throw std::invalid_argument("resize_image: size must be positive");
  if (image.width == width && image.height == height) return image;
  const cv::Mat in(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data()));
  cv::Mat out;
  cv::resize(in, out, {width, height}, 0, 0, cv::INTER_AREA);
  Image resized{width, height, {}};
  resized.rgb.assign(out.data, out.data + out.total() * 3);
  return resized;
}

Tensor frames_tensor(const std::vector<Image>& frames) {
  const int w = frames.empty() ? 0 : frames[0].width, h = frames.empty() ? 0 : frames[0].height;
  Tensor t(Shape{Index(frames.size()), h, w, 3});
  const size_t per_frame = size_t(3) * w * h;
  for (size_t i = 0; i < frames.size(); ++i) {
    if (frames[i].width != w || frames[i].height != h || frames[i].rgb.size() != per_frame)
      throw std::invalid_argument("frames_tensor: the frames differ in size");
    for (size_t p = 0; p < per_frame; ++p) t.data[Index(i * per_frame + p)] = frames[i].rgb[p];
  }
  return t;
}

Image tensor_frame(const Tensor& frames, Index f) {
  const Index h = frames.shape.at(1), w = frames.shape.at(2), per_frame = h * w * 3;
  Image image{int(w), int(h), std::vector<uint8_t>(size_t(per_frame))};
  for (Index p = 0; p < per_frame; ++p)
    image.rgb[size_t(p)] = uint8_t(frames.data[f * per_frame + p]);
  return image;
}

}  // namespace slv
