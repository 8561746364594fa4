// Pinhole cameras: intrinsics, extrinsics and the projection both ways. The camera frame is the
// optical one: z forward (depth), x right, y down; pixel (u, v) has its centre at (u + 0.5, v +
// 0.5).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

namespace pivot::sim {

struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 0, fy = 0;  // focal lengths, pixels
  double cx = 0, cy = 0;  // principal point, pixels (continuous coordinates)

  // Intel RealSense D415-like: 65° × 40° field of view, principal point at the image centre.
  [[nodiscard]] static CameraIntrinsics d415(int width = 640, int height = 480);
};

struct Camera {
  std::string name;
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d X_WCam = Eigen::Isometry3d::Identity();  // camera (optical frame) in world
};

// The ray direction in the camera frame through continuous pixel coordinates (x, y), with z = 1.
[[nodiscard]] inline Eigen::Vector3d pixel_ray(const CameraIntrinsics& k, double x, double y) {
  return {(x - k.cx) / k.fx, (y - k.cy) / k.fy, 1.0};
}

// A point in the camera frame from pixel centre (u, v) and its depth (z, metres).
[[nodiscard]] inline Eigen::Vector3d deproject(const CameraIntrinsics& k, int u, int v,
                                               double depth) {
  return pixel_ray(k, u + 0.5, v + 0.5) * depth;
}

// Continuous pixel coordinates of a camera-frame point with z > 0.
[[nodiscard]] inline Eigen::Vector2d project(const CameraIntrinsics& k,
                                             const Eigen::Vector3d& p_CamP) {
  return {k.fx * p_CamP.x() / p_CamP.z() + k.cx, k.fy * p_CamP.y() / p_CamP.z() + k.cy};
}

// A camera at `eye` looking at `target`, image "up" as close to `up` as possible.
[[nodiscard]] Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                                        const Eigen::Vector3d& up = Eigen::Vector3d::UnitZ());

}  // namespace pivot::sim
