// Recording and drawing the contact engine's state: MCAP messages a Foxglove-style viewer
// animates, and debug markers for the renderer.
#pragma once

#include <cstdint>

#include "pivot/sim/physics.hpp"
#include "pivot/sim/png.hpp"

namespace pivot::logs {
class Recorder;
}

namespace pivot::sim {

class MarkerList;

// Topics: "/sim/world" (foxglove.SceneUpdate: the static shelf on the first call, then every
// body, contact points and force arrows, and the fingertip's commanded directions) and
// "/sim/state" (pivot.SimState). Log time is the simulated time plus `t0_ns`, so the same run
// gives the same bytes. `newtons_per_metre` scales force arrows.
Status log_physics_state(logs::Recorder& recorder, const PhysicsModel& model,
                         const PhysicsData& data, bool include_static, std::uint64_t t0_ns = 0,
                         double newtons_per_metre = 50.0);

// Contact points (dots), contact forces (arrows, scaled by 1 / newtons_per_metre) and the
// fingertip's velocity-controlled directions (green) and force (red) for render_debug_images.
void add_physics_markers(const PhysicsModel& model, const PhysicsData& data, MarkerList& markers,
                         double newtons_per_metre = 50.0);

// The engine's world as seen by `camera`: shelf, objects and fingertip with add_physics_markers.
Status render_physics_image(const PhysicsModel& model, const PhysicsData& data,
                            const Camera& camera, RgbaImage& image);

}  // namespace pivot::sim
