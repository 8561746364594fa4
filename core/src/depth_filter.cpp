// remove_depth_edges: the 3×3 depth range by OpenCV's dilate and erode.
#include "pivot/depth_filter.hpp"

#include <cfloat>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <string>

namespace pivot {

logs::Status remove_depth_edges(int width, int height, std::span<float> depth,
                                const DepthEdgeOptions& options, int* dropped) {
  if (dropped) *dropped = 0;
  if (width <= 0 || height <= 0)
    return logs::Status::error("depth image size " + std::to_string(width) + " x " +
                               std::to_string(height) + " must be positive");
  if (depth.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height))
    return logs::Status::error("depth image has " + std::to_string(depth.size()) + " pixels, not " +
                               std::to_string(width) + " x " + std::to_string(height));
  if (!(std::isfinite(options.min_jump) && options.min_jump >= 0 &&
        std::isfinite(options.relative_jump) && options.relative_jump >= 0))
    return logs::Status::error("depth edge options must be finite and non-negative");
  cv::Mat z(height, width, CV_32F, depth.data());
  const cv::Mat returned = z > 0;
  // Misses must not count as neighbours: 0 never raises the max, +FLT_MAX never lowers the min.
  cv::Mat high, low, z_for_min = z.clone();
  z_for_min.setTo(FLT_MAX, ~returned);
  cv::dilate(z, high, cv::Mat());  // 3×3; the border never wins (OpenCV's default)
  cv::erode(z_for_min, low, cv::Mat());
  cv::Mat threshold = cv::max(z * options.relative_jump, options.min_jump);
  const cv::Mat drop = returned & ((high - low) > threshold);
  if (dropped) *dropped = cv::countNonZero(drop);
  z.setTo(0.0f, drop);
  return logs::Status::ok();
}

}  // namespace pivot
