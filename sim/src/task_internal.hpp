// Geometry shared by task sampling and the task loop.
#pragma once

#include <Eigen/Core>

#include "pivot/perception.hpp"

namespace pivot::sim {

// Half the primitive's extent along a world direction (its support distance from the centre).
[[nodiscard]] double primitive_extent(const ObjectPrimitive& object,
                                      const Eigen::Vector3d& direction_W);

// Whether the centre c lies over the plane's patch, the patch grown by the primitive's extents.
[[nodiscard]] bool plane_patch_contains(const EnvironmentPlane& plane, const Eigen::Vector3d& c,
                                        const ObjectPrimitive& object);

}  // namespace pivot::sim
