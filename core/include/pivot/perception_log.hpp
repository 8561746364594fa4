// Recording what perception estimated, on Foxglove scene-update and point-cloud schemas, so a
// viewer draws it over the input: /perception/object (the fitted primitive), /perception/planes
// (the environment planes as thin boxes with normals), /perception/contacts (candidates; red in
// contact), /perception/segmented (the input cloud with a label: 1 object, 2 environment, 0
// unassigned).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>

#include "pivot/perception.hpp"

namespace pivot::logs {
class Recorder;
}  // namespace pivot::logs

namespace pivot {

logs::Status log_perception(logs::Recorder& recorder, const PerceptionResult& result,
                            std::span<const Eigen::Vector3f> points_W, std::uint64_t log_time_ns);

// "cuboid 92.7 x 176.3 x 45.1 mm at (x, y, z) m, yaw 12.0 deg, confidence 0.83".
[[nodiscard]] std::string describe(const ObjectPrimitive& primitive);

}  // namespace pivot
