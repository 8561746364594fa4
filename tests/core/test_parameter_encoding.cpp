// The parameter encoding q of docs/inference.md, against poses and contacts worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "pivot/parameter_encoding.hpp"

namespace pivot {
namespace {

ObjectPrimitive box_at(const Eigen::Vector3d& p, double yaw) {
  ObjectPrimitive o;
  o.dimensions = {0.1, 0.08, 0.14};
  o.X_WO = Eigen::Isometry3d::Identity();
  o.X_WO.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  o.X_WO.translation() = p;
  return o;
}

TEST(ParameterEncoding, TranslationRotationAndContactRelativeToTheCentroid) {
  const ObjectPrimitive box = box_at({0.2, 0.4, 0.07}, 0.3);
  HfvcParameter p;
  // Subgoal: 5 cm along x, turned a further 30° about z.
  p.subgoal.X_WO = box.X_WO;
  p.subgoal.X_WO.translation() += Eigen::Vector3d(0.05, 0, 0);
  p.subgoal.X_WO.linear() =
      Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()).toRotationMatrix() * box.X_WO.linear();
  // The contact on the −y face, a quarter along x: in W that is R_WO · p_OC + p_WO.
  p.contact.p_OC = {0.025, -0.04, 0.0};
  const Eigen::Vector3d centroid(0.21, 0.39, 0.075);
  const std::array<float, 12> q = encode_parameter(box, p, centroid);
  EXPECT_NEAR(q[0], 0.05, 1e-7);
  EXPECT_NEAR(q[1], 0.0, 1e-7);
  EXPECT_NEAR(q[2], 0.0, 1e-7);
  // R_WOgoal · R_WOᵀ is the 30° turn about z: columns (cos, sin, 0) and (−sin, cos, 0).
  const double c = std::cos(M_PI / 6), s = std::sin(M_PI / 6);
  const double want_r[6] = {c, s, 0, -s, c, 0};
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(q[3 + i], want_r[i], 1e-6) << i;
  const double cy = std::cos(0.3), sy = std::sin(0.3);
  const Eigen::Vector3d p_WC(0.2 + cy * 0.025 + sy * 0.04, 0.4 + sy * 0.025 - cy * 0.04, 0.07);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(q[9 + k], p_WC[k] - centroid[k], 1e-7) << k;
}

TEST(ParameterEncoding, StayingPutIsZeroTranslationAndIdentityColumns) {
  const ObjectPrimitive box = box_at({-0.1, 0.3, 0.05}, -1.2);
  HfvcParameter p;
  p.subgoal.X_WO = box.X_WO;
  p.contact.p_OC = Eigen::Vector3d::Zero();
  const std::array<float, 12> q = encode_parameter(box, p, box.X_WO.translation());
  const float want[12] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 0};
  for (int i = 0; i < 12; ++i) EXPECT_NEAR(q[i], want[i], 1e-6) << i;
}

TEST(ParameterEncoding, CentroidIsTheMeanOfThePoints) {
  const std::vector<float> xyz = {0, 0, 0, 1, 2, 3, 2, 4, 9};
  const Eigen::Vector3d c = centroid_of_points(xyz);
  EXPECT_DOUBLE_EQ(c.x(), 1.0);
  EXPECT_DOUBLE_EQ(c.y(), 2.0);
  EXPECT_DOUBLE_EQ(c.z(), 4.0);
  EXPECT_EQ(centroid_of_points({}), Eigen::Vector3d::Zero());
}

}  // namespace
}  // namespace pivot
