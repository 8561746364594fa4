// What a scene may hold: every number is checked against these before it reaches Embree, the
// kinematics or OSMesa (docs/sim.md lists them). Beyond them a scene is refused with a message.
#pragma once

#include <cstddef>
#include <cstdint>

namespace pivot::sim::internal {

inline constexpr std::size_t kMaxSceneObjects = 64;
inline constexpr std::size_t kMaxSceneCameras = 16;
inline constexpr int kMaxImageSide = 4096;                     // pixels, width and height
inline constexpr double kMaxLength = 10.0;                     // m: shelf and object sizes
inline constexpr double kMaxPosition = 100.0;                  // m from the world origin
inline constexpr double kMaxScale = 100.0;                     // object scale factors
inline constexpr double kMaxMass = 1e4;                        // kg
inline constexpr double kMinFocal = 1.0, kMaxFocal = 1e6;      // pixels
inline constexpr double kMaxJointValue = 100.0;                // rad or m
inline constexpr std::uintmax_t kMaxSceneFileBytes = 1 << 24;  // 16 MiB

}  // namespace pivot::sim::internal
