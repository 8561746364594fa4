// PCD and PLY: the same bytes through both readers.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "pivot/point_cloud_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  std::vector<Eigen::Vector3f> points;
  pivot::CloudFileInfo info;
  (void)pivot::parse_pcd(bytes, "fuzz.pcd", points, info);
  (void)pivot::parse_ply(bytes, "fuzz.ply", points, info);
  return 0;
}
