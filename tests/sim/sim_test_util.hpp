// Small builders shared by the simulator's tests.
#pragma once

#include <Eigen/Geometry>
#include <string>

#include "pivot/sim/shapes.hpp"

namespace pivot::sim::testing {

// A labelled box body of full side lengths `size` at X_WB.
inline Body box_body(const std::string& name, const Eigen::Vector3d& size,
                     const Eigen::Isometry3d& X_WB, Label label) {
  Body b;
  b.name = name;
  b.label = label;
  b.mesh = make_box_mesh(size);
  b.X_WB = X_WB;
  return b;
}

inline Eigen::Isometry3d translation(double x, double y, double z) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(x, y, z);
  return X;
}

}  // namespace pivot::sim::testing
