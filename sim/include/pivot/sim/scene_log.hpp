// Recording a captured scene to a log on Foxglove well-known schemas, so it opens in a viewer as a
// 3D view: per camera the depth image, calibration, transform and debug image; the fused cloud; the
// ground-truth object pose and shape and the shelf geometry; the scene file as an attachment.
//
// Topics: /camera/<name>/depth (RawImage 32FC1, metres), /camera/<name>/calibration,
// /camera/<name>/debug (CompressedImage png), /tf (world→shelf, world→object, world→cam_<name>),
// /perception/cloud (PointCloud: x, y, z float32, label uint8), /truth/object (PoseInFrame),
// /truth/scene (SceneUpdate: shelf boards, objects, robot links).
#pragma once

#include <cstdint>
#include <vector>

#include "pivot/sim/capture.hpp"

namespace pivot::logs {
class Recorder;
}  // namespace pivot::logs

namespace pivot::sim {

// The scene file itself is attached as "scene.json" and summarised in metadata "scene".
Status log_scene(logs::Recorder& recorder, const Scene& scene, const SceneCapture& capture,
                 const std::vector<RgbaImage>& debug_images, std::uint64_t log_time_ns);

// Reads back the scene a log recorded (its "scene.json" attachment).
Status scene_from_log(const std::string& mcap_path, Scene& out);

}  // namespace pivot::sim
