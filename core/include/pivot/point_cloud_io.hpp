// Reading point clouds from PCD and PLY files, for perception on clouds from other tools and rigs.
//
// PCD (Point Cloud Library format, version 0.7 and the 0.5/0.6 headers it accepts): DATA ascii or
// binary (little-endian); FIELDS must include x, y and z of TYPE F with SIZE 4 or 8 (COUNT 1);
// every other field (any type, size, count) is skipped; organized (HEIGHT > 1) or not.
// binary_compressed is refused.
//
// PLY: format ascii 1.0 or binary_little_endian 1.0; the "vertex" element's x, y, z properties of
// type float/float32 or double/float64; other vertex properties and other elements (faces, with
// list properties) are skipped. binary_big_endian is refused.
//
// Points are returned as read (the file's frame and units; pivot expects world-frame metres).
// Points with a NaN or infinite coordinate are dropped and counted. Errors name the file's line
// (header, ascii data) or byte offset (binary data) and what was wrong there.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "pivot/logs/status.hpp"

namespace pivot {

struct CloudFileInfo {
  std::string format;         // "pcd ascii", "pcd binary", "ply ascii", "ply binary_little_endian"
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
