#include "pivot/sim/camera_model.hpp"

#include <cmath>

namespace pivot::sim {

CameraIntrinsics CameraIntrinsics::d415(int width, int height) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  const double hfov = 65.0 * M_PI / 180.0, vfov = 40.0 * M_PI / 180.0;
  k.fx = width / (2.0 * std::tan(hfov / 2));
  k.fy = height / (2.0 * std::tan(vfov / 2));
  k.cx = width / 2.0;
  k.cy = height / 2.0;
  return k;
}

Eigen::Isometry3d look_at(const Eigen::Vector3d& eye, const Eigen::Vector3d& target,
                          const Eigen::Vector3d& up) {
  // Optical frame: z toward the target, x to the image's right, y down.
  const Eigen::Vector3d z = (target - eye).normalized();
  Eigen::Vector3d x = z.cross(up);
  if (x.norm() < 1e-9) x = z.unitOrthogonal();
  x.normalize();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear().col(0) = x;
  X.linear().col(1) = y;
  X.linear().col(2) = z;
  X.translation() = eye;
  return X;
}

}  // namespace pivot::sim
