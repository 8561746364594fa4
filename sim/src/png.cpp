#include "pivot/sim/png.hpp"

#include <png.h>

#include <bit>
#include <cerrno>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace pivot::sim {
namespace {

// libpng reports errors by longjmp, so the functions that call setjmp below hold only trivially
// destructible locals; C++ objects live in their callers.
struct PngError {
  char message[256];
};

constexpr bool kLittleEndian = std::endian::native == std::endian::little;
constexpr long long kMaxPixels = 1LL << 28;  // refuse absurd headers before allocating

[[noreturn]] void on_png_error(png_structp png, png_const_charp message) {
  auto* error = static_cast<PngError*>(png_get_error_ptr(png));
  std::snprintf(error->message, sizeof error->message, "%s", message);
  png_longjmp(png, 1);
}

// Warnings (ancillary-chunk quirks) do not affect the pixels we write or read.
void on_png_warning(png_structp, png_const_charp) {}

// Writes one image whose rows are laid out already; false with error->message set on failure.
bool write_rows(std::FILE* file, int width, int height, int color_type, int bit_depth,
                png_bytep const* rows, PngError* error) {
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, error, on_png_error, on_png_warning);
  if (png == nullptr) {
    std::snprintf(error->message, sizeof error->message, "libpng could not start a writer");
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    if (info == nullptr) std::snprintf(error->message, sizeof error->message, "out of memory");
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height),
               bit_depth, color_type, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_set_compression_level(png, 3);  // debug images: speed over size
  png_write_info(png, info);
  if (bit_depth == 16 && kLittleEndian) png_set_swap(png);  // PNG stores 16-bit big-endian
  png_write_image(png, const_cast<png_bytepp>(rows));
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

// Checks sizes, opens the file and writes `data` as rows of `row_bytes`.
Status write_any(const std::string& path, int width, int height, const std::uint8_t* data,
                 std::size_t data_bytes, int bytes_per_pixel, int color_type, int bit_depth) {
  if (width <= 0 || height <= 0) {
    return Status::error(path + ": cannot write a " + std::to_string(width) + "x" +
                         std::to_string(height) + " image");
  }
  const std::size_t row_bytes = static_cast<std::size_t>(width) * bytes_per_pixel;
  if (data_bytes != row_bytes * height) {
    return Status::error(path + ": pixel buffer holds " + std::to_string(data_bytes) +
                         " bytes but a " + std::to_string(width) + "x" + std::to_string(height) +
                         " image needs " + std::to_string(row_bytes * height));
  }
  std::vector<png_bytep> rows(height);
  for (int r = 0; r < height; ++r) rows[r] = const_cast<png_bytep>(data + r * row_bytes);
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) {
    return Status::error(path + ": cannot open for writing: " + std::strerror(errno));
  }
  PngError error{};
  const bool written = write_rows(file, width, height, color_type, bit_depth, rows.data(), &error);
  const int close_errno = std::fclose(file) == 0 ? 0 : errno;
  if (!written) return Status::error(path + ": " + error.message);
  if (close_errno != 0)
    return Status::error(path + ": write failed: " + std::strerror(close_errno));
  return Status::ok();
}

struct PngHeader {
  png_uint_32 width, height;
  int bit_depth, color_type;
};

// Creates a reader on `file` and reads the header; on failure destroys it and returns false.
bool read_header(std::FILE* file, png_structp* png, png_infop* info, PngHeader* header,
                 PngError* error) {
  *png = png_create_read_struct(PNG_LIBPNG_VER_STRING, error, on_png_error, on_png_warning);
  if (*png == nullptr) {
    std::snprintf(error->message, sizeof error->message, "libpng could not start a reader");
    return false;
  }
  *info = png_create_info_struct(*png);
  if (*info == nullptr || setjmp(png_jmpbuf(*png))) {
    if (*info == nullptr) std::snprintf(error->message, sizeof error->message, "out of memory");
    png_destroy_read_struct(png, info, nullptr);
    return false;
  }
  png_init_io(*png, file);
  png_read_info(*png, *info);
  header->width = png_get_image_width(*png, *info);
  header->height = png_get_image_height(*png, *info);
  header->bit_depth = png_get_bit_depth(*png, *info);
  header->color_type = png_get_color_type(*png, *info);
  return true;
}

// Sets the transforms to 8-bit RGBA (rgba) or 16-bit native grey, then reads the rows.
bool read_rows(png_structp png, png_infop info, const PngHeader* header, bool rgba,
               std::size_t row_bytes, png_bytep const* rows, PngError* error) {
  if (setjmp(png_jmpbuf(png))) return false;
  if (rgba) {
    const bool has_trns = png_get_valid(png, info, PNG_INFO_tRNS) != 0;
    if (header->color_type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
    if (header->color_type == PNG_COLOR_TYPE_GRAY && header->bit_depth < 8) {
      png_set_expand_gray_1_2_4_to_8(png);
    }
    if (has_trns) png_set_tRNS_to_alpha(png);
    if (header->bit_depth == 16) png_set_strip_16(png);
    if ((header->color_type & PNG_COLOR_MASK_COLOR) == 0) png_set_gray_to_rgb(png);
    if ((header->color_type & PNG_COLOR_MASK_ALPHA) == 0 && !has_trns) {
      png_set_filler(png, 0xff, PNG_FILLER_AFTER);
    }
  } else if (kLittleEndian) {
    png_set_swap(png);
  }
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  if (png_get_rowbytes(png, info) != row_bytes) {
    std::snprintf(error->message, sizeof error->message, "unexpected row size %zu after conversion",
                  static_cast<std::size_t>(png_get_rowbytes(png, info)));
    return false;
  }
  png_read_image(png, const_cast<png_bytepp>(rows));
  png_read_end(png, nullptr);
  return true;
}

// Reads `path` into `pixels` (bytes_per_pixel after conversion); !rgba demands a 16-bit grey file.
template <class Pixels>
Status read_any(const std::string& path, bool rgba, int bytes_per_pixel, int& width, int& height,
                Pixels& pixels) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) {
    return Status::error(path + ": cannot open for reading: " + std::strerror(errno));
  }
  png_structp png = nullptr;
  png_infop info = nullptr;
  PngHeader header{};
  PngError error{};
  if (!read_header(file, &png, &info, &header, &error)) {
    std::fclose(file);
    return Status::error(path + ": " + error.message);
  }
  Status status;
  if (static_cast<long long>(header.width) * header.height > kMaxPixels) {
    status = Status::error(path + ": image of " + std::to_string(header.width) + "x" +
                           std::to_string(header.height) + " pixels is too large");
  } else if (!rgba && (header.color_type != PNG_COLOR_TYPE_GRAY || header.bit_depth != 16)) {
    status = Status::error(path + ": not a 16-bit grey PNG (colour type " +
                           std::to_string(header.color_type) + ", " +
                           std::to_string(header.bit_depth) + " bits)");
  } else {
    const std::size_t row_bytes = static_cast<std::size_t>(header.width) * bytes_per_pixel;
    pixels.resize(row_bytes * header.height / sizeof(typename Pixels::value_type));
    auto* data = reinterpret_cast<std::uint8_t*>(pixels.data());
    std::vector<png_bytep> rows(header.height);
    for (png_uint_32 r = 0; r < header.height; ++r) rows[r] = data + r * row_bytes;
    if (read_rows(png, info, &header, rgba, row_bytes, rows.data(), &error)) {
      width = static_cast<int>(header.width);
      height = static_cast<int>(header.height);
    } else {
      status = Status::error(path + ": " + error.message);
    }
  }
  png_destroy_read_struct(&png, &info, nullptr);
  std::fclose(file);
  return status;
}

}  // namespace

Status write_png(const std::string& path, const RgbaImage& image) {
  return write_any(path, image.width, image.height, image.pixels.data(), image.pixels.size(), 4,
                   PNG_COLOR_TYPE_RGBA, 8);
}

Status write_png(const std::string& path, const RgbImage& image) {
  return write_any(path, image.width, image.height, image.pixels.data(), image.pixels.size(), 3,
                   PNG_COLOR_TYPE_RGB, 8);
}

Status write_png(const std::string& path, const Gray16Image& image) {
  return write_any(path, image.width, image.height,
                   reinterpret_cast<const std::uint8_t*>(image.pixels.data()),
                   image.pixels.size() * 2, 2, PNG_COLOR_TYPE_GRAY, 16);
}

Status encode_png(const RgbaImage& image, std::vector<std::uint8_t>& out) {
  out.clear();
  const std::size_t row_bytes = static_cast<std::size_t>(image.width) * 4;
  if (image.width <= 0 || image.height <= 0 || image.pixels.size() != row_bytes * image.height) {
    return Status::error("encode_png: a " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                         " image with " + std::to_string(image.pixels.size()) + " bytes of pixels");
  }
  std::vector<png_bytep> rows(image.height);
  for (int r = 0; r < image.height; ++r) rows[r] = const_cast<png_bytep>(image.pixels.data() + r * row_bytes);
  // The file writer, aimed at a growing memory buffer.
  char* buffer = nullptr;
  std::size_t size = 0;
  std::FILE* file = open_memstream(&buffer, &size);
  if (file == nullptr) return Status::error(std::string("encode_png: ") + std::strerror(errno));
  PngError error{};
  const bool written = write_rows(file, image.width, image.height, PNG_COLOR_TYPE_RGBA, 8, rows.data(), &error);
  std::fclose(file);
  if (written) out.assign(buffer, buffer + size);
  std::free(buffer);
  return written ? Status::ok() : Status::error(std::string("encode_png: ") + error.message);
}

Status read_png(const std::string& path, RgbaImage& out) {
  return read_any(path, true, 4, out.width, out.height, out.pixels);
}

Status read_png(const std::string& path, Gray16Image& out) {
  return read_any(path, false, 2, out.width, out.height, out.pixels);
}

}  // namespace pivot::sim
