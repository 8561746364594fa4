// Tests of the PCD and PLY readers on files whose bytes are laid out here by hand, following the
// published PCD 0.7 and PLY 1.0 descriptions (not written by the readers' code), and on PCD files
// written by the Point Cloud Library (an independent writer; its reader checks the hand-laid LZF).
#include <gtest/gtest.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "pivot/perception.hpp"
#include "pivot/point_cloud_io.hpp"
#include "pivot/sim/capture.hpp"

namespace pivot {
namespace {

template <typename T>
void put(std::string& bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));  // little-endian host: the files' byte order
  bytes.append(raw, sizeof(T));
}

std::string message(const logs::Status& s) { return s.is_ok() ? "ok" : s.message(); }

TEST(PointCloudIo, AsciiPcdOrganizedWithExtraFieldsAndNaN) {
  const std::string file =
      "# .PCD v0.7 - Point Cloud Data file format\n"
      "VERSION 0.7\n"
      "FIELDS x y z rgb intensity\n"
      "SIZE 4 4 4 4 4\n"
      "TYPE F F F F F\n"
      "COUNT 1 1 1 1 1\n"
      "WIDTH 3\n"
      "HEIGHT 2\n"
      "VIEWPOINT 0 0 0 1 0 0 0\n"
      "POINTS 6\n"
      "DATA ascii\n"
      "0.1 0.2 0.3 4.2108e+06 7\n"
      "-1.5 2.25 3e-3 0 0\n"
      "nan nan nan 0 0\n"
      "1 2 3 0 1\r\n"
      "4 5 6 0 1\n"
      "7 8 -9.5 0 1\n";
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  ASSERT_EQ(message(parse_pcd(file, "a.pcd", points, info)), "ok");
  ASSERT_EQ(points.size(), 5u);
  EXPECT_EQ(info.dropped_non_finite, 1);
  EXPECT_EQ(info.declared, 6);
  EXPECT_EQ(info.width, 3);
  EXPECT_EQ(info.height, 2);
  EXPECT_EQ(info.format, "pcd ascii");
  EXPECT_EQ(points[0], Eigen::Vector3f(0.1f, 0.2f, 0.3f));
  EXPECT_EQ(points[1], Eigen::Vector3f(-1.5f, 2.25f, 0.003f));
  EXPECT_EQ(points[4], Eigen::Vector3f(7, 8, -9.5f));
}

// Binary PCD: normal_x F4, x F4, y F4, z F8, label U2, hist F4 × 3 (34 bytes a point).
std::string binary_pcd(const std::vector<Eigen::Vector3d>& pts, int declared) {
  std::string s =
      "VERSION .7\nFIELDS normal_x x y z label hist\nSIZE 4 4 4 8 2 4\nTYPE F F F F U F\n"
      "COUNT 1 1 1 1 1 3\nWIDTH " +
      std::to_string(declared) + "\nHEIGHT 1\nPOINTS " + std::to_string(declared) +
      "\nDATA binary\n";
  for (const Eigen::Vector3d& p : pts) {
    put(s, 9.0f);
    put(s, static_cast<float>(p.x()));
    put(s, static_cast<float>(p.y()));
    put(s, p.z());
    put(s, std::uint16_t{513});
    for (int k = 0; k < 3; ++k) put(s, -1.0f);
  }
  return s;
}

TEST(PointCloudIo, BinaryPcdSkipsOtherFields) {
  const std::vector<Eigen::Vector3d> pts = {{0.5, -0.25, 0.125}, {NAN, 1, 1}, {1, 2, 3.000001}};
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  ASSERT_EQ(message(parse_pcd(binary_pcd(pts, 3), "b.pcd", points, info)), "ok");
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(info.dropped_non_finite, 1);
  EXPECT_EQ(info.format, "pcd binary");
  EXPECT_EQ(points[0], Eigen::Vector3f(0.5f, -0.25f, 0.125f));
  EXPECT_EQ(points[1], Eigen::Vector3f(1, 2, 3.000001f));
}

TEST(PointCloudIo, PcdErrorsNameTheLineOrOffset) {
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  const std::string truncated = binary_pcd({{0, 0, 0}, {1, 1, 1}}, 3);
  EXPECT_EQ(message(parse_pcd(truncated, "t.pcd", points, info)),
            "t.pcd: byte offset " + std::to_string(truncated.size()) +
                ": binary data ends after 2 of 3 points (34 bytes each)");
  const std::string head = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA ascii\n";
  EXPECT_EQ(message(parse_pcd(head + "1 2 3\n4 five 6\n", "c.pcd", points, info)),
            "c.pcd: line 8: 'five' is not a number (field y)");
  EXPECT_EQ(message(parse_pcd(head + "1 2 3\n4 5\n", "c.pcd", points, info)),
            "c.pcd: line 8: point has 2 values, the FIELDS need 3");
  EXPECT_EQ(message(parse_pcd(head + "1 2 3\n", "c.pcd", points, info)),
            "c.pcd: line 8: file ends after 1 of 2 points");
  EXPECT_EQ(message(parse_pcd("FIELDS x y\nSIZE 4 4\nTYPE F F\nPOINTS 1\nDATA ascii\n1 2\n",
                              "d.pcd", points, info)),
            "d.pcd: line 5: FIELDS lack x, y or z");
  EXPECT_EQ(message(parse_pcd("FIELDS x y z\nSIZE 4 4 4\nTYPE I F F\nPOINTS 1\nDATA ascii\n",
                              "e.pcd", points, info)),
            "e.pcd: line 5: field x must be TYPE F, SIZE 4 or 8, COUNT 1 (is I4 x1)");
  EXPECT_EQ(message(parse_pcd("FIELDS x y z\nSIZE 4 4\n", "f.pcd", points, info)),
            "f.pcd: line 2: SIZE has 2 entries for 3 FIELDS");
  EXPECT_EQ(message(parse_pcd("FIELDS x y z\nDATA binary_lzf\n", "g.pcd", points, info)),
            "g.pcd: line 2: DATA 'binary_lzf' is not ascii, binary or binary_compressed");
  EXPECT_EQ(message(parse_pcd("FIELDS x y z\nWIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n", "h.pcd",
                              points, info)),
            "h.pcd: line 5: WIDTH x HEIGHT = 4 but POINTS 3");
  EXPECT_EQ(message(parse_pcd("FIELDS x y z\nCOLOUR 1\n", "i.pcd", points, info)),
            "i.pcd: line 2: unknown header keyword 'COLOUR'");
  EXPECT_EQ(message(parse_pcd("", "j.pcd", points, info)),
            "j.pcd: line 1: file ends in the header (no DATA line)");
}

// Data past the points the header declares is an error naming both counts (blank lines after the
// last ascii point are not data).
TEST(PointCloudIo, PcdDataPastTheDeclaredPointsIsAnError) {
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  const std::string head = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nPOINTS 2\nDATA ascii\n";
  EXPECT_EQ(message(parse_pcd(head + "1 2 3\n4 5 6\n7 8 9\n\n10 11 12\n", "a.pcd", points, info)),
            "a.pcd: line 9: the header declares 2 points but the data has 4 (2 more from this "
            "line on)");
  ASSERT_EQ(message(parse_pcd(head + "1 2 3\n4 5 6\n\n \t\r\n", "b.pcd", points, info)), "ok");
  EXPECT_EQ(points.size(), 2u);
  const std::string four = binary_pcd({{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}}, 3);
  const std::string at_end = "byte offset " + std::to_string(four.size() - 34) + ": ";
  EXPECT_EQ(message(parse_pcd(four, "c.pcd", points, info)),
            "c.pcd: " + at_end +
                "the header declares 3 points (34 bytes each) but the binary data holds 4");
  EXPECT_EQ(message(parse_pcd(four + "ab", "d.pcd", points, info)),
            "d.pcd: " + at_end +
                "the header declares 3 points (34 bytes each) but the binary data holds 4 and 2 "
                "bytes more");
  EXPECT_EQ(message(parse_pcd(four.substr(0, four.size() - 34) + "\n", "e.pcd", points, info)),
            "e.pcd: " + at_end +
                "the header declares 3 points (34 bytes each) but the binary data holds 3 and 1 "
                "byte more");
}

// Values beyond a double's range are named as such; nan and inf spellings are non-finite points,
// dropped and counted; finite values a float cannot hold are named too.
TEST(PointCloudIo, OutOfRangeCoordinatesAreNamed) {
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  const std::string head = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 1\nDATA ascii\n";
  EXPECT_EQ(message(parse_pcd(head + "1e400 2 3\n", "a.pcd", points, info)),
            "a.pcd: line 6: '1e400' is out of range for a double (field x)");
  EXPECT_EQ(message(parse_pcd(head + "1 -1e400 3\n", "a.pcd", points, info)),
            "a.pcd: line 6: '-1e400' is out of range for a double (field y)");
  EXPECT_EQ(message(parse_pcd(head + "1 2 1e-400\n", "a.pcd", points, info)),
            "a.pcd: line 6: '1e-400' is out of range for a double (field z)");
  EXPECT_EQ(message(parse_pcd(head + "1 2 1e39\n", "a.pcd", points, info)),
            "a.pcd: line 6: '1e39' is out of range for a float, pivot's point type (field z)");
  EXPECT_EQ(message(parse_pcd(head + "1 2 -3.4028236e38\n", "a.pcd", points, info)),
            "a.pcd: line 6: '-3.4028236e38' is out of range for a float, pivot's point type (field "
            "z)");
  EXPECT_EQ(message(parse_pcd(head + "1e400x 2 3\n", "a.pcd", points, info)),
            "a.pcd: line 6: '1e400x' is not a number (field x)");
  const std::string seven = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nPOINTS 7\nDATA ascii\n";
  ASSERT_EQ(message(parse_pcd(seven + "nan 1 1\n1 -nan 1\n1 1 inf\n-inf 1 1\nNaN 1 1\n1 INF 1\n"
                                      "3.40282347e+38 -1e-30 4.9e-324\n",
                              "b.pcd", points, info)),
            "ok");
  EXPECT_EQ(info.dropped_non_finite, 6);
  ASSERT_EQ(points.size(), 1u);
  EXPECT_EQ(points[0], Eigen::Vector3f(std::numeric_limits<float>::max(), -1e-30f, 0));
  const std::string ply =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty "
      "float y\nproperty float z\nend_header\n";
  EXPECT_EQ(message(parse_ply(ply + "1 2 1e400\n", "c.ply", points, info)),
            "c.ply: line 8: '1e400' is out of range for a double (vertex z)");
  // Binary doubles past a float's range (field z of binary_pcd is SIZE 8, 12 bytes in).
  const std::string big = binary_pcd({{1, 2, 3}, {4, 5, -1e300}}, 2);
  EXPECT_EQ(message(parse_pcd(big, "d.pcd", points, info)),
            "d.pcd: byte offset " + std::to_string(big.size() - 34 + 12) +
                ": point 1: z = -1e+300 is out of range for a float, pivot's point type");
  std::string bply =
      "ply\nformat binary_little_endian 1.0\nelement vertex 1\nproperty double x\n"
      "property float y\nproperty float z\nend_header\n";
  const std::size_t x_at = bply.size();
  put(bply, 1e300);
  put(bply, 1.0f);
  put(bply, 2.0f);
  EXPECT_EQ(message(parse_ply(bply, "e.ply", points, info)),
            "e.ply: byte offset " + std::to_string(x_at) +
                ": vertex 0: x = 1e+300 is out of range for a float, pivot's point type");
}

// binary_compressed by hand, 3 points of x, y, z. The LZF stream: a literal run (x0 = 1), a short
// back-reference copying it (x1), a long one of 16 bytes from 8 back, overlapping what it writes
// (x2, y0, y1, y2), and a literal run of the z block (2, NaN, -0.5): 23 bytes for 36.
std::string compressed_header(int points) {
  return "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " +
         std::to_string(points) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " +
         std::to_string(points) + "\nDATA binary_compressed\n";
}

std::string hand_lzf() {
  std::string z;
  z += '\x03';  // literal run of 4
  put(z, 1.0f);
  z += "\x40\x03";      // 2 + 2 bytes from 3 + 1 back
  z += "\xe0\x07\x07";  // 7 + 7 + 2 bytes from 7 + 1 back
  z += '\x0b';          // literal run of 12
  put(z, 2.0f);
  put(z, std::numeric_limits<float>::quiet_NaN());
  put(z, -0.5f);
  return z;
}

std::string compressed_pcd(const std::string& header, std::uint32_t packed, std::uint32_t unpacked,
                           const std::string& lzf) {
  std::string s = header;
  put(s, packed);
  put(s, unpacked);
  return s + lzf;
}

TEST(PointCloudIo, BinaryCompressedPcdByHandReadsAsPclReadsIt) {
  const std::string file = compressed_pcd(compressed_header(3), 23, 36, hand_lzf());
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  ASSERT_EQ(message(parse_pcd(file, "h.pcd", points, info)), "ok");
  EXPECT_EQ(info.format, "pcd binary_compressed");
  EXPECT_EQ(info.declared, 3);
  EXPECT_EQ(info.dropped_non_finite, 1);
  EXPECT_EQ(points, (std::vector<Eigen::Vector3f>{{1, 1, 2}, {1, 1, -0.5f}}));
  const std::string path = std::string(PIVOT_TEST_SCRATCH_DIR) + "/hand_compressed.pcd";
  std::ofstream(path, std::ios::binary) << file;
  pcl::PointCloud<pcl::PointXYZ> cloud;
  ASSERT_EQ(pcl::io::loadPCDFile(path, cloud), 0);
  ASSERT_EQ(cloud.size(), 3u);
  EXPECT_EQ(cloud[0].getVector3fMap(), points[0]);
  EXPECT_TRUE(std::isnan(cloud[1].z));
  EXPECT_EQ(cloud[2].getVector3fMap(), points[1]);
}

// A cloud with runs of equal points (long LZF back-references), NaN and infinite coordinates,
// subnormal, signed-zero and extreme floats, and random other fields.
template <typename PointT>
pcl::PointCloud<PointT> sample_pcl_cloud(std::uint32_t width, std::uint32_t height,
                                         std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-10, 10);
  pcl::PointCloud<PointT> c;
  c.resize(std::size_t{width} * height);
  c.width = width;
  c.height = height;
  c.is_dense = false;
  const float special[] = {-0.0f, 1e-40f, std::numeric_limits<float>::max(),
                           std::numeric_limits<float>::lowest(),
                           std::numeric_limits<float>::denorm_min()};
  for (std::size_t i = 0; i < c.size(); ++i) {
    PointT& p = c[i];
    p.x = u(rng);
    p.y = u(rng);
    p.z = u(rng);
    if constexpr (requires { p.intensity; }) p.intensity = u(rng);
    if constexpr (requires { p.r; }) {
      p.r = static_cast<std::uint8_t>(rng());
      p.g = static_cast<std::uint8_t>(rng());
      p.b = static_cast<std::uint8_t>(rng());
    }
    if (i % 7 == 3) p.x = std::numeric_limits<float>::quiet_NaN();
    if (i % 11 == 5) p.z = -std::numeric_limits<float>::infinity();
    if (i % 13 == 1) p.y = special[i % 5];
    if (i > 100 && i < 400) p = c[100];
  }
  return c;
}

template <typename PointT>
std::vector<Eigen::Vector3f> finite_points(const pcl::PointCloud<PointT>& c, int& non_finite) {
  std::vector<Eigen::Vector3f> out;
  non_finite = 0;
  for (const PointT& p : c) {
    if (std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))
      out.emplace_back(p.x, p.y, p.z);
    else
      ++non_finite;
  }
  return out;
}

// Bit for bit, so -0 and subnormals count.
bool same_bits(const std::vector<Eigen::Vector3f>& a, const std::vector<Eigen::Vector3f>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(a[0])) == 0;
}

// Files written by PCL (binary_compressed by two of its writers, binary, ascii) read back to every
// finite point, in order and bit for bit; the non-finite ones are counted.
TEST(PointCloudIo, PclWrittenPcdsReadExactly) {
  const std::string dir = PIVOT_TEST_SCRATCH_DIR;
  const auto rgb = sample_pcl_cloud<pcl::PointXYZRGB>(40, 25, 7);
  const auto intensity = sample_pcl_cloud<pcl::PointXYZI>(3000, 1, 8);
  int rgb_non_finite = 0, intensity_non_finite = 0;
  const std::vector<Eigen::Vector3f> rgb_points = finite_points(rgb, rgb_non_finite);
  const std::vector<Eigen::Vector3f> intensity_points =
      finite_points(intensity, intensity_non_finite);
  ASSERT_GT(rgb_non_finite, 100);
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;

  // pcl::io::savePCDFileBinaryCompressed (PointCloud<T>), organized 40 x 25.
  ASSERT_EQ(pcl::io::savePCDFileBinaryCompressed(dir + "/pcl_rgb_compressed.pcd", rgb), 0);
  ASSERT_EQ(message(read_point_cloud_file(dir + "/pcl_rgb_compressed.pcd", points, info)), "ok");
  EXPECT_EQ(info.format, "pcd binary_compressed");
  EXPECT_EQ(info.declared, 1000);
  EXPECT_EQ(info.width, 40);
  EXPECT_EQ(info.height, 25);
  EXPECT_EQ(info.dropped_non_finite, rgb_non_finite);
  EXPECT_TRUE(same_bits(points, rgb_points));

  // pcl::PCDWriter::writeBinaryCompressed (PCLPointCloud2, to a stream).
  pcl::PCLPointCloud2 blob;
  pcl::toPCLPointCloud2(intensity, blob);
  std::ostringstream os;
  ASSERT_EQ(pcl::PCDWriter().writeBinaryCompressed(os, blob), 0);
  ASSERT_EQ(message(parse_pcd(os.str(), "i.pcd", points, info)), "ok");
  EXPECT_EQ(info.declared, 3000);
  EXPECT_EQ(info.dropped_non_finite, intensity_non_finite);
  EXPECT_TRUE(same_bits(points, intensity_points));

  // pcl::PCDWriter's binary and ascii (9 digits: floats round-trip) writers.
  pcl::PCDWriter writer;
  ASSERT_EQ(writer.writeBinary(dir + "/pcl_rgb_binary.pcd", rgb), 0);
  ASSERT_EQ(message(read_point_cloud_file(dir + "/pcl_rgb_binary.pcd", points, info)), "ok");
  EXPECT_EQ(info.format, "pcd binary");
  EXPECT_TRUE(same_bits(points, rgb_points));
  ASSERT_EQ(writer.writeASCII(dir + "/pcl_intensity_ascii.pcd", intensity, 9), 0);
  ASSERT_EQ(message(read_point_cloud_file(dir + "/pcl_intensity_ascii.pcd", points, info)), "ok");
  EXPECT_EQ(info.format, "pcd ascii");
  EXPECT_EQ(info.dropped_non_finite, intensity_non_finite);
  EXPECT_TRUE(same_bits(points, intensity_points));

  // An empty cloud: PCL writes sizes 0 and 0 and no LZF data.
  pcl::PointCloud<pcl::PointXYZ> empty;
  pcl::toPCLPointCloud2(empty, blob);
  std::ostringstream es;
  ASSERT_EQ(pcl::PCDWriter().writeBinaryCompressed(es, blob), 0);
  ASSERT_EQ(message(parse_pcd(es.str(), "e.pcd", points, info)), "ok");
  EXPECT_TRUE(points.empty());
}

TEST(PointCloudIo, BinaryCompressedPcdErrorsNameTheOffset) {
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  const auto parse = [&](const std::string& file) {
    return message(parse_pcd(file, "z.pcd", points, info));
  };
  const auto at = [](std::size_t offset, const std::string& what) {
    return "z.pcd: byte offset " + std::to_string(offset) + ": " + what;
  };
  const std::string head = compressed_header(3), lzf = hand_lzf();
  const std::size_t d = head.size();  // where the two sizes start
  // The sizes against the header and the file.
  EXPECT_EQ(parse(head + "12345"),
            at(d + 5,
               "binary_compressed data ends after 5 of the 8 bytes of its compressed and "
               "uncompressed sizes"));
  EXPECT_EQ(parse(compressed_pcd(head, 23, 35, lzf)),
            at(d + 4, "uncompressed size 35 is not the header's 3 points of 12 bytes (36 bytes)"));
  EXPECT_EQ(parse(compressed_pcd(head, 30, 36, lzf)),
            at(d + 8 + 23, "compressed data ends after 23 of its 30 bytes"));
  EXPECT_EQ(parse(compressed_pcd(head, 23, 36, lzf + "ab")),
            at(d + 8 + 23, "the 23 bytes of compressed data are followed by 2 bytes more"));
  const std::string head_1000 = compressed_header(1000);
  EXPECT_EQ(parse(compressed_pcd(head_1000, 100, 12000, std::string(100, '\0'))),
            at(head_1000.size() + 4,
               "uncompressed size 12000 is more than LZF can expand 100 compressed bytes to (88 "
               "times)"));
  const std::string head_big = compressed_header(89478486);
  EXPECT_EQ(parse(compressed_pcd(head_big, 23, 1073741832u, lzf)),
            at(head_big.size() + 4,
               "uncompressed size 1073741832 is more than the reader's limit of 1073741824 "
               "bytes"));
  // Broken LZF streams.
  EXPECT_EQ(parse(compressed_pcd(head, 2, 36, "\x40\x03")),
            at(d + 8,
               "LZF back-reference reaches 4 bytes back, past the start of the output (0 bytes "
               "so far)"));
  EXPECT_EQ(parse(compressed_pcd(head, 4, 36, lzf.substr(0, 4))),
            at(d + 8,
               "LZF literal run of 4 bytes is cut off by the end of the compressed data (3 bytes "
               "left)"));
  EXPECT_EQ(parse(compressed_pcd(head, 9, 36, lzf.substr(0, 9))),
            at(d + 8 + 7, "LZF back-reference is cut off by the end of the compressed data"));
  EXPECT_EQ(parse(compressed_pcd(head, 10, 36, lzf.substr(0, 10))),
            at(d + 8 + 10, "LZF data decompresses to 24 bytes, not the 36 declared"));
  EXPECT_EQ(parse(compressed_pcd(head, 25, 36, lzf + std::string("\x00\xaa", 2))),
            at(d + 8 + 23, "LZF data decompresses to more than the 36 bytes declared"));
  EXPECT_EQ(parse(compressed_pcd(head, 8, 36, lzf.substr(0, 5) + "\xe0\x1f\x03")),
            at(d + 8 + 5, "LZF data decompresses to more than the 36 bytes declared"));
  // A double z past a float's range, in the decompressed data.
  std::string f8 = "\x0f";
  put(f8, 1.0f);
  put(f8, 2.0f);
  put(f8, 1e300);
  EXPECT_EQ(parse(compressed_pcd("FIELDS x y z\nSIZE 4 4 8\nPOINTS 1\nDATA binary_compressed\n", 17,
                                 16, f8)),
            "z.pcd: decompressed point 0: z = 1e+300 is out of range for a float, pivot's point "
            "type");
}

// A PCL-written file cut anywhere is an error; with any byte of its LZF data replaced it reads as
// an error naming a byte offset, or (where LZF cannot tell) as other points, never a crash.
TEST(PointCloudIo, DamagedPclCompressedPcdsAreErrors) {
  const auto cloud = sample_pcl_cloud<pcl::PointXYZI>(150, 1, 9);
  pcl::PCLPointCloud2 blob;
  pcl::toPCLPointCloud2(cloud, blob);
  std::ostringstream os;
  ASSERT_EQ(pcl::PCDWriter().writeBinaryCompressed(os, blob), 0);
  const std::string file = os.str();
  const std::size_t lzf = file.find("DATA binary_compressed\n") + 23 + 8;
  ASSERT_LT(lzf, file.size());
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  for (std::size_t cut = 0; cut < file.size(); ++cut)
    ASSERT_NE(message(parse_pcd(file.substr(0, cut), "m.pcd", points, info)), "ok") << cut;
  int errors = 0;
  for (std::size_t i = lzf; i < file.size(); ++i) {
    for (const char b : {'\x00', '\x1f', '\x20', '\xe0', '\xff'}) {
      std::string damaged = file;
      damaged[i] = b;
      const std::string m = message(parse_pcd(damaged, "m.pcd", points, info));
      if (m == "ok") continue;
      ++errors;
      ASSERT_EQ(m.rfind("m.pcd: byte offset ", 0), 0u) << m;
    }
  }
  EXPECT_GT(errors, 0);
}

// Sizes and counts from the header are checked against the bytes that follow it before anything
// is reserved or read; echoed tokens are printable and short.
TEST(PointCloudIo, HeaderCountsAreBoundedByTheFile) {
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  const std::string xyz = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\n";
  EXPECT_EQ(message(parse_pcd(xyz + "WIDTH 2000000000\nDATA binary\n" + std::string(24, '\0'),
                              "a.pcd", points, info)),
            "a.pcd: byte offset 88: binary data ends after 2 of 2000000000 points (12 bytes each)");
  // 4e18 points of 12 bytes would wrap a 64-bit byte count.
  EXPECT_EQ(message(parse_pcd(xyz + "WIDTH 2000000000\nHEIGHT 2000000000\nDATA binary\n", "b.pcd",
                              points, info)),
            "b.pcd: byte offset 82: binary data ends after 0 of 4000000000000000000 points (12 "
            "bytes each)");
  EXPECT_EQ(message(parse_pcd(xyz + "WIDTH 3000000000\nDATA ascii\n", "c.pcd", points, info)),
            "c.pcd: line 4: WIDTH 3000000000 is larger than 2147483647");
  EXPECT_EQ(message(parse_pcd(xyz + "POINTS 7\nHEIGHT 2\nDATA ascii\n", "d.pcd", points, info)),
            "d.pcd: line 6: POINTS 7 is not a multiple of HEIGHT 2");
  EXPECT_EQ(message(parse_pcd(xyz + "HEIGHT 0\nPOINTS 0\nDATA ascii\n", "e.pcd", points, info)),
            "e.pcd: line 6: HEIGHT is 0 (an unorganized cloud has 1)");
  EXPECT_EQ(message(parse_pcd("FIELDS x y z w\nSIZE 4 4 4 8\nTYPE F F F F\nCOUNT 1 1 1 "
                              "1000000\nPOINTS 1\nDATA binary\n",
                              "f.pcd", points, info)),
            "f.pcd: line 6: FIELDS make a point of more than 1048576 bytes (at field 'w')");
  // Raw bytes and long tokens in the header come back escaped and cut.
  EXPECT_EQ(message(parse_pcd("FIELDS x y z\n\x01\xff\x80junk\n", "g.pcd", points, info)),
            "g.pcd: line 2: unknown header keyword '\\x01\\xff\\x80junk'");
  EXPECT_EQ(
      message(parse_pcd("FIELDS x y z\n" + std::string(100, 'K') + "\n", "h.pcd", points, info)),
      "h.pcd: line 2: unknown header keyword '" + std::string(40, 'K') + "...' (100 bytes)");
  const std::string ply = "ply\nformat binary_little_endian 1.0\n";
  EXPECT_EQ(message(parse_ply(ply +
                                  "element vertex 1000000\nproperty float x\nproperty float "
                                  "y\nproperty float z\nend_header\n" +
                                  std::string(120, '\0'),
                              "i.ply", points, info)),
            "i.ply: line 7: element 'vertex' declares 1000000 entries of at least 12 bytes, more "
            "than the 120 bytes after the header hold");
  EXPECT_EQ(message(parse_ply(ply + "element junk 5\nelement vertex 0\nproperty float x\n"
                                    "property float y\nproperty float z\nend_header\n",
                              "j.ply", points, info)),
            "j.ply: line 8: element 'junk' declares 5 entries but no properties");
}

// A device file is named, not read until memory runs out.
TEST(PointCloudIo, DeviceFilesAreRefused) {
  const std::string dev = std::string(PIVOT_TEST_SCRATCH_DIR) + "/zero.pcd";
  std::remove(dev.c_str());
  ASSERT_EQ(::symlink("/dev/zero", dev.c_str()), 0);
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  EXPECT_EQ(message(read_point_cloud_file(dev, points, info)), dev + ": not a regular file");
  std::remove(dev.c_str());
}

// The inputs that once hung or crashed the readers (../shared/regressions/clouds).
TEST(PointCloudIo, RegressionInputs) {
  const std::string dir = std::string(PIVOT_SHARED_DIR) + "/regressions/clouds/";
  if (!std::ifstream(dir + "pcd_need_overflow.pcd"))
    GTEST_SKIP() << "regression inputs not found at " << dir << " (a user's clone)";
  const std::pair<const char*, const char*> cases[] = {
      {"hang-case_595.ply",
       "line 10: element 'junk' declares 4611686018427387904 entries but no properties"},
      {"ply_noprop_huge.ply",
       "line 8: element 'junk' declares 9223372036854775807 entries but no properties"},
      {"pcd_need_overflow.pcd", "line 6: WIDTH 4611686018427387904 is larger than 2147483647"},
      {"pcd_wh_overflow.pcd", "line 6: WIDTH 4611686018427387904 is larger than 2147483647"},
      {"pcd_offset_int_overflow.pcd",
       "line 9: FIELDS make a point of more than 1048576 bytes (at field 'f0')"},
      {"pcd_no_width_no_points.pcd", "line 6: the header has neither WIDTH nor POINTS before DATA"},
      {"unclear_error-case_309.pcd", "line 5: the header has neither WIDTH nor POINTS before DATA"},
  };
  for (const auto& [file, want] : cases) {
    std::vector<Eigen::Vector3f> points;
    CloudFileInfo info;
    EXPECT_EQ(message(read_point_cloud_file(dir + file, points, info)), dir + file + ": " + want);
  }
}

TEST(PointCloudIo, AsciiPlyWithFacesAndColours) {
  const std::string file =
      "ply\nformat ascii 1.0\ncomment made by hand\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty double z\nproperty uchar red\nproperty uchar green\n"
      "property uchar blue\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
      "0 0 0 255 0 0\n1.5 -2 0.25 0 255 0\ninf 1 1 0 0 255\n3 0 1 2\n";
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  ASSERT_EQ(message(parse_ply(file, "a.ply", points, info)), "ok");
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(info.dropped_non_finite, 1);
  EXPECT_EQ(info.format, "ply ascii");
  EXPECT_EQ(points[1], Eigen::Vector3f(1.5f, -2, 0.25f));
}

// Binary PLY: a face element (with a list) before the vertices, which are x float, y double,
// an int confidence, z float.
std::string binary_ply(int vertices_written) {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement face 2\n"
      "property list uchar int vertex_indices\nelement vertex 3\nproperty float x\n"
      "property double y\nproperty int confidence\nproperty float32 z\nend_header\n";
  put(s, std::uint8_t{3});
  for (int k = 0; k < 3; ++k) put(s, std::int32_t{k});
  put(s, std::uint8_t{4});
  for (int k = 0; k < 4; ++k) put(s, std::int32_t{k});
  for (int v = 0; v < vertices_written; ++v) {
    put(s, 0.25f * static_cast<float>(v));
    put(s, -1.0 * v);
    put(s, std::int32_t{-7});
    put(s, 10.0f + static_cast<float>(v));
  }
  return s;
}

TEST(PointCloudIo, BinaryPlySkipsFacesAndOtherProperties) {
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  ASSERT_EQ(message(parse_ply(binary_ply(3), "b.ply", points, info)), "ok");
  ASSERT_EQ(points.size(), 3u);
  EXPECT_EQ(info.format, "ply binary_little_endian");
  EXPECT_EQ(points[2], Eigen::Vector3f(0.5f, -2, 12));
}

TEST(PointCloudIo, PlyErrorsNameTheLineOrOffset) {
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  const std::string truncated = binary_ply(2);
  EXPECT_EQ(message(parse_ply(truncated, "t.ply", points, info)),
            "t.ply: byte offset " + std::to_string(truncated.size()) +
                ": file ends inside vertex 2 of 3");
  EXPECT_EQ(message(parse_ply("ply\nformat binary_big_endian 1.0\n", "b.ply", points, info)),
            "b.ply: line 2: format binary_big_endian is not supported");
  EXPECT_EQ(message(parse_ply("PLY\n", "c.ply", points, info)),
            "c.ply: line 1: not a PLY file (the first line is not 'ply')");
  const std::string head = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\n";
  EXPECT_EQ(message(parse_ply(head + "property float y\nend_header\n", "d.ply", points, info)),
            "d.ply: line 6: vertex element lacks x, y or z");
  EXPECT_EQ(message(parse_ply(head + "property float y\nproperty int z\nend_header\n", "e.ply",
                              points, info)),
            "e.ply: line 7: vertex property z is int, not float or double");
  const std::string xyz = head + "property float y\nproperty float z\nend_header\n";
  EXPECT_EQ(message(parse_ply(xyz + "1 2 3\n1 2 x\n", "f.ply", points, info)),
            "f.ply: line 9: 'x' is not a number (vertex z)");
  EXPECT_EQ(message(parse_ply(xyz + "1 2 3\n", "f.ply", points, info)),
            "f.ply: line 9: file ends after 1 of 2 vertex entries");
  EXPECT_EQ(message(parse_ply(xyz + "1 2 3 4\n", "f.ply", points, info)),
            "f.ply: line 8: vertex has 4 values, expected 3");
  EXPECT_EQ(message(parse_ply(head + "property quad y\n", "g.ply", points, info)),
            "g.ply: line 5: unknown property type 'quad'");
}

TEST(PointCloudIo, ReadsFilesByExtension) {
  const std::string dir = PIVOT_TEST_SCRATCH_DIR;
  const std::string pcd = dir + "/io_test.PCD", ply = dir + "/io_test.ply";
  std::ofstream(pcd, std::ios::binary) << binary_pcd({{1, 2, 3}}, 1);
  std::ofstream(ply, std::ios::binary) << binary_ply(3);
  std::vector<Eigen::Vector3f> points;
  CloudFileInfo info;
  ASSERT_EQ(message(read_point_cloud_file(pcd, points, info)), "ok");
  EXPECT_EQ(points.size(), 1u);
  ASSERT_EQ(message(read_point_cloud_file(ply, points, info)), "ok");
  EXPECT_EQ(points.size(), 3u);
  EXPECT_EQ(message(read_point_cloud_file(dir + "/missing.ply", points, info)),
            dir + "/missing.ply: cannot open");
  EXPECT_EQ(message(read_point_cloud_file(dir + "/cloud.xyz", points, info)),
            dir + "/cloud.xyz: not a .pcd or .ply file");
}

// A simulated scene's fused cloud written as binary PLY and ASCII PCD (by hand here), read back and
// perceived: the same estimate as perceiving the cloud directly. The files stay in the scratch
// folder for `pivot perceive FILE`.
TEST(PointCloudIo, SimulatedSceneThroughFilesPerceivesTheSame) {
  sim::Scene scene;
  ASSERT_TRUE(sim::sample_scene(1000, {}, scene).is_ok());
  sim::SceneCapture cap;
  ASSERT_TRUE(sim::capture_scene(scene, {}, cap).is_ok());
  const std::vector<Eigen::Vector3f>& cloud = cap.fused.positions;
  std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex " +
                    std::to_string(cloud.size()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  std::string pcd = "VERSION 0.7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH " +
                    std::to_string(cloud.size()) + "\nHEIGHT 1\nPOINTS " +
                    std::to_string(cloud.size()) + "\nDATA ascii\n";
  char line[128];
  for (const Eigen::Vector3f& p : cloud) {
    for (int k = 0; k < 3; ++k) put(ply, p(k));
    std::snprintf(line, sizeof(line), "%.9g %.9g %.9g\n", p.x(), p.y(), p.z());
    pcd += line;
  }
  const std::string dir = PIVOT_TEST_SCRATCH_DIR;
  std::ofstream(dir + "/scene_1000.ply", std::ios::binary) << ply;
  std::ofstream(dir + "/scene_1000.pcd", std::ios::binary) << pcd;
  PerceptionResult direct;
  ASSERT_TRUE(perceive(cloud, {}, direct).is_ok());
  for (const std::string& file : {dir + "/scene_1000.ply", dir + "/scene_1000.pcd"}) {
    std::vector<Eigen::Vector3f> points;
    CloudFileInfo info;
    ASSERT_EQ(message(read_point_cloud_file(file, points, info)), "ok");
    ASSERT_EQ(points, cloud) << file;  // %.9g round-trips a float exactly
    PerceptionResult r;
    ASSERT_TRUE(perceive(points, {}, r).is_ok());
    EXPECT_EQ(r.object.dimensions, direct.object.dimensions) << file;
    EXPECT_EQ(r.object_indices, direct.object_indices) << file;
  }
}

}  // namespace
}  // namespace pivot
