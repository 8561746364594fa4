// Filling Foxglove schema messages from pivot's types: log times and rigid poses. For the few
// .cpp files that write Foxglove messages (they include the generated headers themselves).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>

#include "pivot/perception.hpp"

namespace google::protobuf {
class Timestamp;
}  // namespace google::protobuf

namespace foxglove {
class Color;
class Pose;
class SceneEntity;
class SceneUpdate;
}  // namespace foxglove

namespace pivot {

// Nanoseconds of log time as a protobuf Timestamp.
void set_timestamp(google::protobuf::Timestamp* t, std::uint64_t log_time_ns);
// X_AB as a Foxglove pose (position, unit quaternion x, y, z, w).
void set_pose(foxglove::Pose* pose, const Eigen::Isometry3d& X_AB);
// An RGBA colour, components in [0, 1].
void set_colour(foxglove::Color* c, double r, double g, double b, double a);
// A new entity of `update` in the world frame, with its id and log time.
foxglove::SceneEntity* add_entity(foxglove::SceneUpdate& update, const std::string& id,
                                  std::uint64_t log_time_ns);
// The primitive at X_WO as a cube or a cylinder of `entity`, in one RGBA colour.
void add_primitive(foxglove::SceneEntity* entity, const ObjectPrimitive& primitive,
                   const Eigen::Isometry3d& X_WO, double r, double g, double b, double a);

}  // namespace pivot
