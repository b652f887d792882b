// PNG and JPEG through libpng and libjpeg-turbo, giving the pixels OpenCV's IMREAD_COLOR gave
// (16-bit samples truncated to their high byte, alpha dropped, grey and palettes expanded to RGB)
// without OpenCV's codec module, whose dependencies (GDAL among them) were most of the server
// image.
//
// Both libraries report errors by longjmp. Each decoder keeps everything with a destructor in its
// caller, so a jump from inside a library call skips only C frames and plain data.
#include "perception/image_codecs.h"

#include <png.h>

#include <csetjmp>
#include <cstdio>
#include <cstring>
// clang-format off
#include <jpeglib.h>  // after <cstdio>: it uses FILE and size_t without including their headers
// clang-format on

namespace slv::codecs {
namespace {

// What a library's error handler leaves for the decoder: its message, and where to jump.
struct Failure {
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX > 200 ? JMSG_LENGTH_MAX : 200] = "";
};

// ---- PNG ----

struct PngSource {
  const uint8_t* data;
  size_t size, at;
};

void png_failed(png_structp png, png_const_charp message) {
  auto* failure = static_cast<Failure*>(png_get_error_ptr(png));
  std::snprintf(failure->message, sizeof failure->message, "%s", message);
  std::longjmp(failure->jump, 1);
}

void png_warned(png_structp, png_const_charp) {}  // a damaged ancillary chunk is skipped

void png_read_from(png_structp png, png_bytep out, png_size_t n) {
  auto* source = static_cast<PngSource*>(png_get_io_ptr(png));
  if (n > source->size - source->at) png_error(png, "the data ends inside the image");
  std::memcpy(out, source->data + source->at, n);
  source->at += n;
}

// Reads the image into `out` (sized here, between library calls). False with failure->message.
bool read_png(png_structp png, png_infop info, PngSource* source, Failure* failure, Image* out) {
  if (setjmp(failure->jump)) return false;
  png_set_read_fn(png, source, png_read_from);
  png_read_info(png, info);
  const int depth = png_get_bit_depth(png, info), colour = png_get_color_type(png, info);
  if (depth == 16) png_set_strip_16(png);
  png_set_strip_alpha(png);
  if (colour == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if ((colour & PNG_COLOR_MASK_COLOR) == 0) {
    if (depth < 8) png_set_expand_gray_1_2_4_to_8(png);
    png_set_gray_to_rgb(png);
  }
  const int passes = png_set_interlace_handling(png);
  png_read_update_info(png, info);
  const png_uint_32 width = png_get_image_width(png, info),
                    height = png_get_image_height(png, info);
  if (png_get_rowbytes(png, info) != size_t(3) * width)
    png_error(png, "unexpected row layout after the RGB transforms");
  out->width = int(width);
  out->height = int(height);
  out->rgb.resize(size_t(3) * width * height);
  for (int pass = 0; pass < passes; ++pass)
    for (png_uint_32 y = 0; y < height; ++y)
      png_read_row(png, out->rgb.data() + size_t(3) * width * y, nullptr);
  png_read_end(png, nullptr);
  return true;
}

struct PngSink {
  std::vector<uint8_t>* bytes;
};

void png_write_to(png_structp png, png_bytep data, png_size_t n) {
  auto* sink = static_cast<PngSink*>(png_get_io_ptr(png));
  bool stored = true;
  try {
    sink->bytes->insert(sink->bytes->end(), data, data + n);
  } catch (const std::bad_alloc&) {
    stored = false;  // no exception may cross libpng's frames: report it as libpng's error
  }
  if (!stored) png_error(png, "out of memory");
}

void png_flush(png_structp) {}

bool write_png_bytes(png_structp png, png_infop info, const Image& image, PngSink* sink,
                     Failure* failure) {
  if (setjmp(failure->jump)) return false;
  png_set_write_fn(png, sink, png_write_to, png_flush);
  png_set_IHDR(png, info, png_uint_32(image.width), png_uint_32(image.height), 8,
               PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y)
    png_write_row(png, image.rgb.data() + size_t(3) * image.width * y);
  png_write_end(png, nullptr);
  return true;
}

// ---- JPEG ----

struct JpegErrors {
  jpeg_error_mgr manager;  // first, so the library's pointer is also this struct's
  Failure* failure;
};

void jpeg_failed(j_common_ptr jpeg) {
  auto* errors = reinterpret_cast<JpegErrors*>(jpeg->err);
  jpeg->err->format_message(jpeg, errors->failure->message);
  std::longjmp(errors->failure->jump, 1);
}

// A warning (the data ends early, a marker is damaged) means libjpeg would invent pixels: fail.
void jpeg_noted(j_common_ptr jpeg, int level) {
  if (level < 0) jpeg_failed(jpeg);
}

bool read_jpeg(jpeg_decompress_struct* jpeg, const uint8_t* data, size_t size, Failure* failure,
               Image* out) {
  if (setjmp(failure->jump)) return false;
  jpeg_mem_src(jpeg, data, static_cast<unsigned long>(size));
  jpeg_read_header(jpeg, TRUE);
  if (jpeg->jpeg_color_space == JCS_CMYK || jpeg->jpeg_color_space == JCS_YCCK) {
    std::snprintf(failure->message, sizeof failure->message, "CMYK JPEG (send RGB or grey)");
    return false;
  }
  jpeg->out_color_space = JCS_RGB;  // grey is replicated to R, G and B
  jpeg_start_decompress(jpeg);
  out->width = int(jpeg->output_width);
  out->height = int(jpeg->output_height);
  out->rgb.resize(size_t(3) * jpeg->output_width * jpeg->output_height);
  while (jpeg->output_scanline < jpeg->output_height) {
    JSAMPROW row = out->rgb.data() + size_t(3) * jpeg->output_width * jpeg->output_scanline;
    jpeg_read_scanlines(jpeg, &row, 1);
  }
  jpeg_finish_decompress(jpeg);
  return true;
}

}  // namespace

Image decode_png(const uint8_t* data, size_t size) {
  Failure failure;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &failure, png_failed, png_warned);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_read_struct(&png, nullptr, nullptr);
    throw std::bad_alloc();
  }
  PngSource source{data, size, 0};
  Image image;
  bool read = false;
  try {
    read = read_png(png, info, &source, &failure, &image);
  } catch (...) {  // the pixel buffer's allocation
    png_destroy_read_struct(&png, &info, nullptr);
    throw;
  }
  png_destroy_read_struct(&png, &info, nullptr);
  if (!read) throw ImageError(std::string("damaged PNG: ") + failure.message);
  return image;
}

Image decode_jpeg(const uint8_t* data, size_t size) {
  Failure failure;
  jpeg_decompress_struct jpeg;
  JpegErrors errors;
  jpeg.err = jpeg_std_error(&errors.manager);
  errors.manager.error_exit = jpeg_failed;
  errors.manager.emit_message = jpeg_noted;
  errors.failure = &failure;
  jpeg_create_decompress(&jpeg);
  Image image;
  bool read = false;
  try {
    read = read_jpeg(&jpeg, data, size, &failure, &image);
  } catch (...) {
    jpeg_destroy_decompress(&jpeg);
    throw;
  }
  jpeg_destroy_decompress(&jpeg);
  if (!read) throw ImageError(std::string("damaged or unsupported JPEG: ") + failure.message);
  return image;
}

std::vector<uint8_t> encode_png(const Image& image) {
  Failure failure;
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, &failure, png_failed, png_warned);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info) {
    png_destroy_write_struct(&png, nullptr);
    throw std::bad_alloc();
  }
  std::vector<uint8_t> bytes;
  bytes.reserve(image.rgb.size() + 1024);  // most PNGs fit: few reallocations inside libpng
  PngSink sink{&bytes};
  const bool written = write_png_bytes(png, info, image, &sink, &failure);
  png_destroy_write_struct(&png, &info);
  if (!written) throw std::runtime_error(std::string("encode_png: ") + failure.message);
  return bytes;
}

}  // namespace slv::codecs
