// Depth-image clean-up before fusion or deprojection: removal of the flying pixels a stereo depth
// camera leaves at every silhouette (a matching window straddling a depth edge returns a depth
// between the two surfaces). On OpenCV's morphology (docs/dependencies.md).
#pragma once

#include <span>

#include "pivot/logs/status.hpp"

namespace pivot {

struct DepthEdgeOptions {
  double min_jump = 0.015;      // metres
  double relative_jump = 0.04;  // of the pixel's own depth
};

// Drops (sets to 0) every returned pixel whose 3×3 neighbourhood of returns spans more depth than
// max(min_jump, relative_jump · z): the pixels on both sides of each depth edge, where flying
// pixels are; a slanted surface's neighbours differ by far less. Pixels at 0 (no return) are
// neither dropped nor counted as neighbours. `dropped` (optional) receives the count.
// Allocates (OpenCV's buffers) on every call. Errors: non-positive sizes, a depth span that is not
// width × height, options that are negative or not finite.
[[nodiscard]] logs::Status remove_depth_edges(int width, int height, std::span<float> depth,
                                              const DepthEdgeOptions& options = {},
                                              int* dropped = nullptr);

}  // namespace pivot
