// Image decoding, encoding and resizing: round trips keep the pixels, a decompression bomb is
// refused from its header, and damaged or foreign bytes give an ImageError, never a crash.
#include <gtest/gtest.h>

#include <cstdio>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "perception/image.h"

namespace slv {
namespace {

Image gradient(int width, int height) {
  Image image{width, height, std::vector<uint8_t>(size_t(3) * width * height)};
  for (size_t i = 0; i < image.rgb.size(); ++i) image.rgb[i] = uint8_t(i * 7 % 251);
  return image;
}

std::vector<uint8_t> encode(const Image& image, const std::string& extension) {
  cv::Mat rgb(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.rgb.data())), bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<uint8_t> bytes;
  EXPECT_TRUE(cv::imencode(extension, bgr, bytes));
  return bytes;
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
  const std::vector<uint8_t> jpeg = encode(flat, ".jpg");
  const Image image = decode_image(jpeg.data(), jpeg.size());
  EXPECT_EQ(image.width, 16);
  EXPECT_EQ(image.height, 8);
  EXPECT_NEAR(image.rgb[0], 200, 4);  // red stays red: the channels are not swapped
  EXPECT_NEAR(image.rgb[2], 40, 4);
}

TEST(Image, RefusesAnImageLargerThanTheLimitFromItsHeader) {
  // A valid PNG of 64x64 with its header claiming 100000x100000: refused before decoding.
  std::vector<uint8_t> png = encode(gradient(64, 64), ".png");
  for (int at : {16, 20}) {
    png[at] = 0, png[at + 1] = 0x01, png[at + 2] = 0x86, png[at + 3] = 0xa0;  // 100000
  }
  try {
    decode_image(png.data(), png.size());
    FAIL() << "decoded";
  } catch (const ImageError& e) {
    EXPECT_NE(std::string(e.what()).find("exceeds the limit"), std::string::npos) << e.what();
  }
  const std::vector<uint8_t> small = encode(gradient(64, 64), ".png");
  EXPECT_THROW(decode_image(small.data(), small.size(), 64 * 63), ImageError);
  EXPECT_NO_THROW(decode_image(small.data(), small.size(), 64 * 64));
}

TEST(Image, DamagedOrForeignBytesGiveAnImageError) {
  const std::vector<uint8_t> png = encode(gradient(32, 32), ".png"),
                             jpeg = encode(gradient(32, 32), ".jpg");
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
