// Small builders shared by the simulator's tests.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <string>

#include "pivot/sim/depth_camera.hpp"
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

// A shelf-like scene that exercises every path: static floor and wall, a tilted dynamic object.
inline DepthScene shelf_scene(const DepthSceneOptions& options = {}) {
  DepthScene scene;
  EXPECT_TRUE(scene.init(options).is_ok());
  EXPECT_TRUE(scene
                  .add_static(box_body("floor", {0.5, 0.3, 0.02}, translation(0, 0.15, -0.01),
                                       Label::kShelfBottom))
                  .is_ok());
  EXPECT_TRUE(scene
                  .add_static(box_body("wall", {0.5, 0.02, 0.3}, translation(0, 0.31, 0.15),
                                       Label::kShelfWall))
                  .is_ok());
  Eigen::Isometry3d X_WO = translation(0.02, 0.15, 0.03);
  X_WO.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(
      scene.add_dynamic(box_body("object", {0.09, 0.18, 0.045}, X_WO, Label::kObject)).is_ok());
  EXPECT_TRUE(scene.commit().is_ok());
  return scene;
}

}  // namespace pivot::sim::testing
