// PNG files for debug images and depth maps, through libpng. Images are row-major with row 0 at the
// top, as image files store them. Errors are returned as Status messages that name the file.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pivot/logs/status.hpp"

namespace pivot::sim {

using logs::Status;

// 8-bit RGBA, 4 bytes per pixel (r, g, b, a), pixels.size() == 4 * width * height. Copyable.
struct RgbaImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;
};

// 8-bit RGB, 3 bytes per pixel, pixels.size() == 3 * width * height. Copyable.
struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;
};

// 16-bit grey, one value per pixel (for depth maps, e.g. depth_mm), pixels.size() == width *
// height.
struct Gray16Image {
  int width = 0;
  int height = 0;
  std::vector<std::uint16_t> pixels;
};

// Writes an 8-bit RGBA / 8-bit RGB / 16-bit grey PNG, replacing the file. Errors: zero or negative
// size, a pixel buffer of the wrong length, the file not openable or writable (with strerror), or
// libpng's own message; each prefixed with the path.
Status write_png(const std::string& path, const RgbaImage& image);
Status write_png(const std::string& path, const RgbImage& image);
Status write_png(const std::string& path, const Gray16Image& image);

// Reads any PNG as 8-bit RGBA: grey and palette are expanded, 16-bit channels keep their high byte,
// a missing alpha becomes 255. No gamma conversion: stored values come back as stored.
// The PNG file's bytes of an RGBA image, in memory (for logging as a compressed image).
Status encode_png(const RgbaImage& image, std::vector<std::uint8_t>& out);
Status read_png(const std::string& path, RgbaImage& out);
// Reads a 16-bit grey PNG exactly; any other colour type or bit depth is an error naming it.
// Read errors name the file and say what failed (not openable, not a PNG, truncated); on error
// `out` is unspecified.
Status read_png(const std::string& path, Gray16Image& out);

}  // namespace pivot::sim
