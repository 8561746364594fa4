// Geometry shared by task sampling and the task loop.
#pragma once

#include <Eigen/Core>

#include "pivot/perception.hpp"

namespace pivot::sim {

// Whether the centre c lies over the plane's patch, the patch grown by the primitive's extents.
[[nodiscard]] bool plane_patch_contains(const EnvironmentPlane& plane, const Eigen::Vector3d& c,
                                        const ObjectPrimitive& object);

}  // namespace pivot::sim
