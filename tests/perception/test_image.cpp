// Image decoding, encoding and resizing: round trips keep the pixels, every PNG colour type and
// grey JPEG come out as RGB, a decompression bomb is refused from its header, and damaged or
// foreign bytes give an ImageError, never a crash. The test images are written here with libpng
// and libjpeg-turbo, so each test says what its bytes hold.
#include <gtest/gtest.h>
#include <png.h>

#include <cstdio>
#include <cstdlib>
// clang-format off
#include <jpeglib.h>  // after <cstdio>: it uses FILE and size_t without including their headers
// clang-format on

#include "perception/image.h"

namespace slv {
namespace {

Image gradient(int width, int height) {
  Image image{width, height, std::vector<uint8_t>(size_t(3) * width * height)};
  for (size_t i = 0; i < image.rgb.size(); ++i) image.rgb[i] = uint8_t(i * 7 % 251);
  return image;
}

void append(png_structp png, png_bytep data, png_size_t n) {
  auto* bytes = static_cast<std::vector<uint8_t>*>(png_get_io_ptr(png));
  bytes->insert(bytes->end(), data, data + n);
}

// A PNG of `colour_type` and `depth` whose rows are `rows` as libpng takes them (samples
// big-endian), with `palette` for a palette image.
std::vector<uint8_t> png_bytes(int width, int height, int colour_type, int depth,
                               const std::vector<uint8_t>& rows,
                               const std::vector<png_color>& palette = {}) {
  std::vector<uint8_t> bytes;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png_create_info_struct(png);
  if (setjmp(png_jmpbuf(png))) std::abort();  // a bug in the test's own image
  png_set_write_fn(png, &bytes, append, nullptr);
  png_set_IHDR(png, info, width, height, depth, colour_type, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  if (!palette.empty()) png_set_PLTE(png, info, palette.data(), int(palette.size()));
  png_write_info(png, info);
  const size_t row_bytes = rows.size() / height;
  for (int y = 0; y < height; ++y) png_write_row(png, rows.data() + row_bytes * y);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return bytes;
}

// A baseline JPEG of `samples` (1 per pixel: grey; 3: RGB; 4: CMYK) at quality 90.
std::vector<uint8_t> jpeg_bytes(int width, int height, int components,
                                const std::vector<uint8_t>& samples) {
  jpeg_compress_struct jpeg;
  jpeg_error_mgr errors;
  jpeg.err = jpeg_std_error(&errors);
  jpeg_create_compress(&jpeg);
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  jpeg_mem_dest(&jpeg, &buffer, &size);
  jpeg.image_width = width;
  jpeg.image_height = height;
  jpeg.input_components = components;
  jpeg.in_color_space = components == 1 ? JCS_GRAYSCALE : components == 3 ? JCS_RGB : JCS_CMYK;
  jpeg_set_defaults(&jpeg);
  jpeg_set_quality(&jpeg, 90, TRUE);
  jpeg_start_compress(&jpeg, TRUE);
  for (int y = 0; y < height; ++y) {
    JSAMPROW row = const_cast<uint8_t*>(samples.data()) + size_t(components) * width * y;
    jpeg_write_scanlines(&jpeg, &row, 1);
  }
  jpeg_finish_compress(&jpeg);
  jpeg_destroy_compress(&jpeg);
  std::vector<uint8_t> bytes(buffer, buffer + size);
  std::free(buffer);
  return bytes;
}

Image decode(const std::vector<uint8_t>& bytes) {
  return decode_image(bytes.data(), bytes.size());
}

std::vector<uint8_t> jpeg_bytes(const Image& image) {
  return jpeg_bytes(image.width, image.height, 3, image.rgb);
}

TEST(Image, PngRoundTripKeepsEveryPixel) {
  const Image image = gradient(5, 3);
  const std::string path = testing::TempDir() + "slv_image_test.png";
  write_png(image, path);
  const Image read = read_image(path);
  std::remove(path.c_str());
  EXPECT_EQ(read.width, 5);
  EXPECT_EQ(read.height, 3);
  EXPECT_EQ(read.rgb, image.rgb);
}

TEST(Image, EncodedPngDecodesToTheSamePixels) {
  const Image image = gradient(7, 5);
  const std::vector<uint8_t> png = encode_png(image);
  EXPECT_EQ(decode_image(png.data(), png.size()).rgb, image.rgb);
  EXPECT_THROW(encode_png(Image{2, 2, {}}), std::invalid_argument);
}

TEST(Image, DecodesJpegToTheRightSize) {
  Image flat{16, 8, std::vector<uint8_t>(16 * 8 * 3)};
  for (size_t i = 0; i < flat.rgb.size(); i += 3) flat.rgb[i] = 200, flat.rgb[i + 2] = 40;
  const std::vector<uint8_t> jpeg = jpeg_bytes(flat);
  const Image image = decode_image(jpeg.data(), jpeg.size());
  EXPECT_EQ(image.width, 16);
  EXPECT_EQ(image.height, 8);
  EXPECT_NEAR(image.rgb[0], 200, 4);  // red stays red: the channels are not swapped
  EXPECT_NEAR(image.rgb[2], 40, 4);
}

TEST(Image, EveryPngColourTypeDecodesToEightBitRgb) {
  // Two pixels each: grey 8-bit, grey and alpha, RGBA, 16-bit RGB (the high byte is kept), a
  // 2-bit palette and 1-bit grey (expanded to 0 and 255).
  const Image grey = decode(png_bytes(2, 1, PNG_COLOR_TYPE_GRAY, 8, {10, 200}));
  EXPECT_EQ(grey.rgb, (std::vector<uint8_t>{10, 10, 10, 200, 200, 200}));
  const Image grey_alpha = decode(png_bytes(2, 1, PNG_COLOR_TYPE_GRAY_ALPHA, 8, {10, 0, 200, 255}));
  EXPECT_EQ(grey_alpha.rgb, (std::vector<uint8_t>{10, 10, 10, 200, 200, 200}));
  const Image rgba = decode(png_bytes(2, 1, PNG_COLOR_TYPE_RGBA, 8, {1, 2, 3, 0, 4, 5, 6, 9}));
  EXPECT_EQ(rgba.rgb, (std::vector<uint8_t>{1, 2, 3, 4, 5, 6}));
  const Image deep = decode(
      png_bytes(2, 1, PNG_COLOR_TYPE_RGB, 16, {1, 255, 2, 0, 3, 128, 250, 1, 251, 2, 252, 3}));
  EXPECT_EQ(deep.rgb, (std::vector<uint8_t>{1, 2, 3, 250, 251, 252}));
  const Image palette = decode(png_bytes(2, 1, PNG_COLOR_TYPE_PALETTE, 2, {0b0010'0000},
                                         {{9, 8, 7}, {0, 0, 0}, {200, 100, 50}}));
  EXPECT_EQ(palette.rgb, (std::vector<uint8_t>{9, 8, 7, 200, 100, 50}));
  const Image bits = decode(png_bytes(2, 1, PNG_COLOR_TYPE_GRAY, 1, {0b0100'0000}));
  EXPECT_EQ(bits.rgb, (std::vector<uint8_t>{0, 0, 0, 255, 255, 255}));
}

TEST(Image, GreyJpegIsReplicatedAndCmykIsRefused) {
  const Image grey = decode(jpeg_bytes(8, 8, 1, std::vector<uint8_t>(64, 90)));
  ASSERT_EQ(grey.rgb.size(), 8u * 8 * 3);
  EXPECT_NEAR(grey.rgb[0], 90, 2);
  EXPECT_EQ(grey.rgb[0], grey.rgb[1]);
  EXPECT_EQ(grey.rgb[1], grey.rgb[2]);
  const std::vector<uint8_t> cmyk = jpeg_bytes(8, 8, 4, std::vector<uint8_t>(256, 30));
  try {
    decode_image(cmyk.data(), cmyk.size());
    FAIL() << "decoded";
  } catch (const ImageError& e) {
    EXPECT_NE(std::string(e.what()).find("CMYK"), std::string::npos) << e.what();
  }
}

TEST(Image, RefusesAnImageLargerThanTheLimitFromItsHeader) {
  // A valid PNG of 64x64 with its header claiming 100000x100000: refused before decoding.
  std::vector<uint8_t> png = encode_png(gradient(64, 64));
  for (int at : {16, 20}) {
    png[at] = 0, png[at + 1] = 0x01, png[at + 2] = 0x86, png[at + 3] = 0xa0;  // 100000
  }
  try {
    decode_image(png.data(), png.size());
    FAIL() << "decoded";
  } catch (const ImageError& e) {
    EXPECT_NE(std::string(e.what()).find("exceeds the limit"), std::string::npos) << e.what();
  }
  const std::vector<uint8_t> small = encode_png(gradient(64, 64));
  EXPECT_THROW(decode_image(small.data(), small.size(), 64 * 63), ImageError);
  EXPECT_NO_THROW(decode_image(small.data(), small.size(), 64 * 64));
}

TEST(Image, DamagedOrForeignBytesGiveAnImageError) {
  const std::vector<uint8_t> png = encode_png(gradient(32, 32)),
                             jpeg = jpeg_bytes(gradient(32, 32));
  const std::vector<uint8_t> text = {'h', 'e', 'l', 'l', 'o'};
  EXPECT_THROW(decode_image(text.data(), text.size()), ImageError);
  EXPECT_THROW(decode_image(png.data(), 0), ImageError);
  for (size_t cut : {size_t(10), size_t(30), png.size() / 2})
    EXPECT_THROW(decode_image(png.data(), cut), ImageError) << cut;
  for (size_t cut : {size_t(3), size_t(20), jpeg.size() / 3})
    EXPECT_THROW(decode_image(jpeg.data(), cut), ImageError) << cut;
  EXPECT_THROW(read_image("/nonexistent/frame.png"), ImageError);
}

TEST(Image, ResizeAveragesAreas) {
  Image image{2, 2, {0, 0, 0, 100, 100, 100, 200, 200, 200, 100, 100, 100}};
  const Image one = resize_image(image, 1, 1);
  ASSERT_EQ(one.rgb.size(), 3u);
  EXPECT_EQ(one.rgb[0], 100);
  EXPECT_EQ(resize_image(image, 2, 2).rgb, image.rgb);
  EXPECT_THROW(resize_image(image, 0, 1), std::invalid_argument);
  EXPECT_THROW(resize_image(Image{2, 2, {}}, 1, 1), std::invalid_argument);
}

TEST(Image, FramesTensorRoundTrip) {
  const std::vector<Image> frames = {gradient(4, 3), gradient(4, 3)};
  const Tensor t = frames_tensor(frames);
  EXPECT_EQ(t.shape, (Shape{2, 3, 4, 3}));
  EXPECT_EQ(tensor_frame(t, 1).rgb, frames[1].rgb);
  EXPECT_EQ(tensor_frame(t, 1).width, 4);
  EXPECT_THROW(frames_tensor({gradient(4, 3), gradient(3, 4)}), std::invalid_argument);
}

TEST(WritePng, RefusesBadInput) {
  const Image image{2, 2, std::vector<uint8_t>(12, 128)};
  EXPECT_THROW(write_png(image, testing::TempDir() + "image.jpg"), std::invalid_argument);
  EXPECT_THROW(write_png(Image{2, 2, std::vector<uint8_t>(11)}, testing::TempDir() + "x.png"),
               std::invalid_argument);
  EXPECT_THROW(write_png(image, "/nonexistent_directory/image.png"), std::runtime_error);
}

}  // namespace
}  // namespace slv
