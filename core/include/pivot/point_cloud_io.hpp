// Reading point clouds from PCD and PLY files, for perception on clouds from other tools and rigs.
//
// PCD (Point Cloud Library format, version 0.7 and the 0.5/0.6 headers it accepts): DATA ascii,
// binary (little-endian) or binary_compressed (PCL's format: a uint32 compressed size, a uint32
// uncompressed size, then LZF data that decompresses to every point's field 0, then every point's
// field 1, ...). FIELDS must include x, y and z of TYPE F with SIZE 4 or 8 (COUNT 1); every other
// field (any type, size, count) is skipped; organized (HEIGHT > 1) or not. The body must hold
// exactly the points the header declares (POINTS, or WIDTH x HEIGHT): a short body is an error,
// and so is more data after the last declared point (ascii lines other than blank ones, binary
// bytes; the error names the declared count and what the data holds). binary_compressed's
// uncompressed size must equal the declared points times the point's bytes and be at most 1 GiB,
// and its compressed size must be exactly the bytes that follow the two sizes.
//
// PLY: format ascii 1.0 or binary_little_endian 1.0; the "vertex" element's x, y, z properties of
// type float/float32 or double/float64; other vertex properties and other elements (faces, with
// list properties) are skipped. binary_big_endian is refused.
//
// Points are returned as read, as float32 (the file's frame and units; pivot expects world-frame
// metres). Points with a NaN or infinite coordinate (ascii: nan, inf, -inf and the other spellings
// std::from_chars reads) are dropped and counted in CloudFileInfo::dropped_non_finite. An ascii
// coordinate out of a double's range (1e400, 1e-400), or any finite one out of a float's (1e39), is
// an error, not a non-finite point. Errors name the file's line (header, ascii data) or byte
// offset (binary and compressed data) and what was wrong there.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "pivot/logs/status.hpp"

namespace pivot {

struct CloudFileInfo {
  std::string format;         // "pcd ascii", "pcd binary", "pcd binary_compressed", "ply ascii",
                              // "ply binary_little_endian"
  std::int64_t declared = 0;  // points the header declares
  std::int64_t dropped_non_finite = 0;
  int width = 0, height = 1;  // PCD organisation (PLY: width = points, height = 1)
};

// Parses a whole file's bytes. `name` only labels error messages.
[[nodiscard]] logs::Status parse_pcd(std::string_view bytes, const std::string& name,
                                     std::vector<Eigen::Vector3f>& points, CloudFileInfo& info);
[[nodiscard]] logs::Status parse_ply(std::string_view bytes, const std::string& name,
                                     std::vector<Eigen::Vector3f>& points, CloudFileInfo& info);

// Reads FILE.pcd or FILE.ply (by extension, case-insensitive). Errors also for an unreadable file
// or another extension.
[[nodiscard]] logs::Status read_point_cloud_file(const std::string& path,
                                                 std::vector<Eigen::Vector3f>& points,
                                                 CloudFileInfo& info);

}  // namespace pivot
