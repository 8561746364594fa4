#include "pivot/parameter_encoding.hpp"

#include <cassert>

namespace pivot {

std::array<float, 12> encode_parameter(const ObjectPrimitive& object,
                                       const HfvcParameter& parameter,
                                       const Eigen::Vector3d& p_W_centroid) {
  const Eigen::Isometry3d& X_WO = object.X_WO;
  const Eigen::Isometry3d& X_WG = parameter.subgoal.X_WO;
  const Eigen::Vector3d delta = X_WG.translation() - X_WO.translation();
  const Eigen::Matrix3d R = X_WG.linear() * X_WO.linear().transpose();
  const Eigen::Vector3d contact = X_WO * parameter.contact.p_OC - p_W_centroid;
  std::array<float, 12> q{};
  for (int k = 0; k < 3; ++k) {
    q[k] = static_cast<float>(delta[k]);
    q[3 + k] = static_cast<float>(R(k, 0));
    q[6 + k] = static_cast<float>(R(k, 1));
    q[9 + k] = static_cast<float>(contact[k]);
  }
  return q;
}

Eigen::Vector3d centroid_of_points(std::span<const float> xyz) {
  assert(xyz.size() % 3 == 0);
  const std::size_t n = xyz.size() / 3;
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  if (n == 0) return c;
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) c[k] += xyz[3 * i + k];
  return c / static_cast<double>(n);
}

}  // namespace pivot
