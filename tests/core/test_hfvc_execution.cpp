// The execution's pose comparison (compare_object_poses): errors and ADD agree on symmetric
// poses, against hand-derived values.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "pivot/hfvc_execution.hpp"

namespace {

using Eigen::AngleAxisd;
using Eigen::Isometry3d;
using Eigen::Vector3d;

pivot::ObjectPrimitive box() {
  pivot::ObjectPrimitive o;
  o.type = pivot::PrimitiveType::kCuboid;
  o.dimensions = Vector3d(0.08, 0.05, 0.12);
  return o;
}

pivot::ObjectPrimitive cylinder() {
  pivot::ObjectPrimitive o;
  o.type = pivot::PrimitiveType::kCylinder;
  o.dimensions = Vector3d(0.06, 0.06, 0.10);
  return o;
}

Isometry3d pose(const Vector3d& p, const Eigen::Matrix3d& R) {
  Isometry3d X = Isometry3d::Identity();
  X.linear() = R;
  X.translation() = p;
  return X;
}

TEST(PoseComparison, TranslationAloneIsTheAdd) {
  for (const auto& object : {box(), cylinder()}) {
    const Isometry3d A = pose(Vector3d(0, 0.1, 0.06), Eigen::Matrix3d::Identity());
    const Isometry3d B = pose(Vector3d(0.01, 0.1, 0.06), Eigen::Matrix3d::Identity());
    const pivot::PoseComparison c = pivot::compare_object_poses(object, A, B);
    EXPECT_NEAR(c.position_error, 0.01, 1e-12);
    EXPECT_NEAR(c.rotation_error, 0.0, 1e-9);
    EXPECT_NEAR(c.add, 0.01, 1e-9);  // every point moved 1 cm; a symmetry only adds to it
    EXPECT_TRUE(c.same_stable_pose);
  }
}

TEST(PoseComparison, SymmetricPosesHaveNoErrorAndNoAdd) {
  const Isometry3d A = pose(Vector3d(0, 0.1, 0.06), Eigen::Matrix3d::Identity());
  // A box half-turned about its vertical axis is the same box.
  const Isometry3d B = pose(A.translation(), AngleAxisd(M_PI, Vector3d::UnitZ()).matrix());
  const pivot::PoseComparison c = pivot::compare_object_poses(box(), A, B);
  EXPECT_NEAR(c.rotation_error, 0.0, 1e-9);
  EXPECT_NEAR(c.add, 0.0, 1e-9);
  // A cylinder turned 40° about its axis, or end over end, is the same cylinder.
  for (const Eigen::Matrix3d& R : {Eigen::Matrix3d(AngleAxisd(40 * M_PI / 180, Vector3d::UnitZ())),
                                   Eigen::Matrix3d(AngleAxisd(M_PI, Vector3d::UnitX()))}) {
    const pivot::PoseComparison d =
        pivot::compare_object_poses(cylinder(), A, pose(A.translation(), R));
    EXPECT_NEAR(d.rotation_error, 0.0, 1e-9);
    EXPECT_NEAR(d.add, 0.0, 1e-9);
  }
}

TEST(PoseComparison, QuarterTurnOfABox) {
  // 90° about z is no symmetry of an 8 × 5 cm base: the rotation error is π/2, and the ADD is
  // at most that of the identity pairing, |p_xy|·√2 averaged over the support points.
  const Isometry3d A = pose(Vector3d(0, 0.1, 0.06), Eigen::Matrix3d::Identity());
  const Isometry3d B = pose(A.translation(), AngleAxisd(M_PI / 2, Vector3d::UnitZ()).matrix());
  const pivot::PoseComparison c = pivot::compare_object_poses(box(), A, B);
  EXPECT_NEAR(c.rotation_error, M_PI / 2, 1e-9);
  double identity_add = 0.0;
  const auto points = pivot::primitive_support_points(box());
  for (const Vector3d& p : points) identity_add += std::sqrt(2.0) * p.head<2>().norm();
  identity_add /= static_cast<double>(points.size());
  EXPECT_LE(c.add, identity_add + 1e-12);
  EXPECT_GT(c.add, 0.01);  // no symmetry brings it back
  EXPECT_TRUE(c.same_stable_pose);
}

TEST(PoseComparison, CylinderTippedOverChangesItsStablePose) {
  const Isometry3d A = pose(Vector3d(0, 0.1, 0.05), Eigen::Matrix3d::Identity());
  const Isometry3d B =
      pose(Vector3d(0, 0.1, 0.03), AngleAxisd(M_PI / 2, Vector3d::UnitX()).matrix());
  const pivot::PoseComparison c = pivot::compare_object_poses(cylinder(), A, B);
  EXPECT_NEAR(c.rotation_error, M_PI / 2, 1e-9);
  EXPECT_FALSE(c.same_stable_pose);
}

}  // namespace
