// Tests of HFVC parameter generation (appendix B.1) against hand-built shelves and analytic
// geometry: corner projections, sampled cylinder rims, closed-form tipping displacements.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <vector>

#include "pivot/skill_parameters.hpp"

namespace pivot {
namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kHalfLength = 0.24, kHalfDepth = 0.1, kHalfHeight = 0.15;

Eigen::Isometry3d shelf_pose(double yaw, const Eigen::Vector3d& p_WS = Eigen::Vector3d::Zero()) {
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_WS.translation() = p_WS;
  return X_WS;
}

EnvironmentPlane plane_S(PlaneRole role, const Eigen::Vector3d& n_S, const Eigen::Vector3d& c_S,
                         const Eigen::Vector3d& u_S, const Eigen::Vector3d& v_S, double hu,
                         double hv, const Eigen::Isometry3d& X_WS) {
  EnvironmentPlane p;
  p.role = role;
  p.normal_W = X_WS.linear() * n_S;
  p.centre_W = X_WS * c_S;
  p.offset = p.normal_W.dot(p.centre_W);
  p.axis_u_W = X_WS.linear() * u_S;
  p.axis_v_W = X_WS.linear() * v_S;
  p.half_size = Eigen::Vector2d(hu, hv);
  return p;
}

// Floor z_S = 0 (x in ±0.24, y in ±0.1), left wall x_S = -0.24, right x_S = 0.24, back y_S = 0.1.
std::vector<EnvironmentPlane> make_shelf(const Eigen::Isometry3d& X_WS, bool sides = true,
                                         bool back = true) {
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(),
                        Z = Eigen::Vector3d::UnitZ();
  std::vector<EnvironmentPlane> planes;
  planes.push_back(plane_S(PlaneRole::kFloor, Z, {0, 0, 0}, X, Y, kHalfLength, kHalfDepth, X_WS));
  if (sides) {
    planes.push_back(plane_S(PlaneRole::kLeftWall, X, {-kHalfLength, 0, kHalfHeight}, Y, Z,
                             kHalfDepth, kHalfHeight, X_WS));
    planes.push_back(plane_S(PlaneRole::kRightWall, -X, {kHalfLength, 0, kHalfHeight}, Y, Z,
                             kHalfDepth, kHalfHeight, X_WS));
  }
  if (back)
    planes.push_back(plane_S(PlaneRole::kBackWall, -Y, {0, kHalfDepth, kHalfHeight}, X, Z,
                             kHalfLength, kHalfHeight, X_WS));
  return planes;
}

ObjectPrimitive make_object(PrimitiveType type, const Eigen::Vector3d& dims,
                            const Eigen::Vector3d& p_SO, const Eigen::Matrix3d& R_SO,
                            const Eigen::Isometry3d& X_WS) {
  ObjectPrimitive o;
  o.type = type;
  o.dimensions = dims;
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
  X_SO.linear() = R_SO;
  X_SO.translation() = p_SO;
  o.X_WO = X_WS * X_SO;
  return o;
}

// A 6 × 4 × 10 cm box standing on the floor at (x, y) of the shelf.
ObjectPrimitive make_box(double x, double y, const Eigen::Isometry3d& X_WS = shelf_pose(0.0)) {
  return make_object(PrimitiveType::kCuboid, {0.06, 0.04, 0.10}, {x, y, 0.05},
                     Eigen::Matrix3d::Identity(), X_WS);
}

// Surface samples, independent of the library: a cuboid's 8 corners, a cylinder's two rims.
std::vector<Eigen::Vector3d> hull_points(const ObjectPrimitive& o, const Eigen::Isometry3d& X_WO) {
  std::vector<Eigen::Vector3d> out;
  const Eigen::Vector3d h = 0.5 * o.dimensions;
  if (o.type == PrimitiveType::kCuboid) {
    for (double sx : {-1.0, 1.0})
      for (double sy : {-1.0, 1.0})
        for (double sz : {-1.0, 1.0})
          out.push_back(X_WO * Eigen::Vector3d(sx * h.x(), sy * h.y(), sz * h.z()));
    return out;
  }
  for (int k = 0; k < 4000; ++k) {
    const double a = 2.0 * M_PI * k / 4000;
    for (double sz : {-1.0, 1.0})
      out.push_back(X_WO * Eigen::Vector3d(h.x() * std::cos(a), h.x() * std::sin(a), sz * h.z()));
  }
  return out;
}

double extent_by_samples(const ObjectPrimitive& o, const Eigen::Isometry3d& X_WO,
                         const Eigen::Vector3d& d) {
  double lo = 1e9, hi = -1e9;
  for (const Eigen::Vector3d& p : hull_points(o, X_WO)) {
    lo = std::min(lo, p.dot(d));
    hi = std::max(hi, p.dot(d));
  }
  return hi - lo;
}

double lowest_height(const ObjectPrimitive& o, const Eigen::Isometry3d& X_WO) {
  if (o.type == PrimitiveType::kCylinder) {  // analytic: the rim's lowest point
    const double az = X_WO.linear().col(2).z();
    return X_WO.translation().z() - 0.5 * o.dimensions.z() * std::abs(az) -
           0.5 * o.dimensions.x() * std::sqrt(std::max(0.0, 1.0 - az * az));
  }
  double lo = 1e9;
  for (const Eigen::Vector3d& p : hull_points(o, X_WO)) lo = std::min(lo, p.z());
  return lo;
}

const Subgoal* find_slot(const std::vector<Subgoal>& subgoals, int slot) {
  for (const Subgoal& g : subgoals)
    if (g.slot == slot) return &g;
  return nullptr;
}

std::set<int> slots(const std::vector<Subgoal>& subgoals) {
  std::set<int> out;
  for (const Subgoal& g : subgoals) out.insert(g.slot);
  return out;
}

std::vector<Subgoal> subgoals_of(const ObjectPrimitive& o,
                                 const std::vector<EnvironmentPlane>& planes) {
  std::vector<Subgoal> out;
  const logs::Status s = generate_subgoals(o, planes, ParameterOptions{}, out);
  EXPECT_TRUE(s.is_ok()) << s.message();
  return out;
}

// Properties every subgoal list must have.
void expect_valid(const ObjectPrimitive& o, const std::vector<EnvironmentPlane>& planes,
                  const std::vector<Subgoal>& subgoals) {
  EXPECT_LE(subgoals.size(), 16u);
  const int start_pose = stable_pose(o, o.X_WO);
  for (const Subgoal& g : subgoals) {
    SCOPED_TRACE("slot " + std::to_string(g.slot));
    EXPECT_LE(environment_penetration(o, g.X_WO, planes),
              ParameterOptions{}.intersection_tolerance);
    if (g.kind == SubgoalKind::kTranslate) {
      EXPECT_LT(g.slot, 12);
      EXPECT_NEAR(g.translation_W.norm(),
                  extent_by_samples(o, o.X_WO, g.translation_W.normalized()), 1e-6);
      EXPECT_NEAR((g.X_WO.translation() - o.X_WO.translation() - g.translation_W).norm(), 0, 1e-12);
      const Eigen::Matrix3d R =
          Eigen::AngleAxisd(g.planar_rotation, Eigen::Vector3d::UnitZ()) * o.X_WO.linear();
      EXPECT_NEAR((g.X_WO.linear() - R).norm(), 0, 1e-12);
    } else {
      EXPECT_GE(g.slot, 12);
      EXPECT_NEAR(lowest_height(o, g.X_WO), planes[0].offset, 1e-9);  // floor normal +z
      EXPECT_NE(stable_pose(o, g.X_WO), start_pose);
      EXPECT_NEAR(g.axis_W.norm(), 1.0, 1e-12);
      EXPECT_NEAR(g.axis_W.z(), 0.0, 1e-12);
      EXPECT_NEAR(std::abs(g.angle), M_PI / 2, 1e-12);
    }
  }
}

TEST(EnvironmentAxes, AxisAlignedAndYawedShelves) {
  EnvironmentAxes axes;
  ASSERT_TRUE(environment_axes(make_shelf(shelf_pose(0.0)), axes).is_ok());
  EXPECT_NEAR((axes.x_W - Eigen::Vector3d::UnitX()).norm(), 0, 1e-12);
  EXPECT_NEAR((axes.y_W - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
  EXPECT_NEAR((axes.z_W - Eigen::Vector3d::UnitZ()).norm(), 0, 1e-12);
  const Eigen::Isometry3d X_WS = shelf_pose(7 * kDeg, {0.1, 0.3, 0.2});
  // Side walls, the back wall alone and the floor alone all give the shelf's frame.
  const std::vector<std::pair<bool, bool>> walls = {{true, true}, {true, false}, {false, true}};
  for (const auto& [sides, back] : walls) {
    ASSERT_TRUE(environment_axes(make_shelf(X_WS, sides, back), axes).is_ok());
    EXPECT_NEAR((axes.x_W - X_WS.linear().col(0)).norm(), 0, 1e-12);
    EXPECT_NEAR((axes.y_W - X_WS.linear().col(1)).norm(), 0, 1e-12);
    EXPECT_NEAR((axes.z_W - X_WS.linear().col(2)).norm(), 0, 1e-12);
    EXPECT_NEAR((axes.p_W_floor - X_WS.translation()).norm(), 0, 1e-12);
  }
  ASSERT_TRUE(environment_axes(make_shelf(X_WS, false, false), axes).is_ok());
  EXPECT_NEAR((axes.x_W - X_WS.linear().col(0)).norm(), 0, 1e-12);  // the floor's axis_u_W
}

TEST(EnvironmentAxes, BadPlanes) {
  EnvironmentAxes axes;
  std::vector<EnvironmentPlane> planes = make_shelf(shelf_pose(0.0));
  std::vector<EnvironmentPlane> walls(planes.begin() + 1, planes.end());
  logs::Status s = environment_axes(walls, axes);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("no floor"), std::string::npos) << s.message();
  planes[2].normal_W *= 2.0;
  s = environment_axes(planes, axes);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("planes[2].normal_W is not a unit vector"), std::string::npos);
  planes[2].normal_W = Eigen::Vector3d(NAN, 0, 0);
  s = environment_axes(planes, axes);
  EXPECT_NE(s.message().find("planes[2].normal_W is not finite"), std::string::npos);
}

TEST(SkillParameters, CuboidInTheMiddleGetsAll16) {
  const std::vector<EnvironmentPlane> planes = make_shelf(shelf_pose(0.0));
  const ObjectPrimitive box = make_box(0.0, 0.0);
  const std::vector<Subgoal> subgoals = subgoals_of(box, planes);
  ASSERT_EQ(subgoals.size(), 16u);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(subgoals[i].slot, i);
  expect_valid(box, planes, subgoals);
  // Slot order: +x, -x, +y, -y by the box's extent there, each at -30°, 0, +30°.
  EXPECT_NEAR((subgoals[1].translation_W - Eigen::Vector3d(0.06, 0, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((subgoals[4].translation_W - Eigen::Vector3d(-0.06, 0, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((subgoals[7].translation_W - Eigen::Vector3d(0, 0.04, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((subgoals[10].translation_W - Eigen::Vector3d(0, -0.04, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR(subgoals[0].planar_rotation, -30 * kDeg, 1e-12);
  EXPECT_NEAR(subgoals[2].planar_rotation, 30 * kDeg, 1e-12);
  for (const Subgoal& g : subgoals) EXPECT_EQ(g.against_wall, g.slot == 13);
}

TEST(SkillParameters, TipInFreeSpaceMovesCentreByHalfWidthPlusHalfHeight) {
  const std::vector<EnvironmentPlane> planes = make_shelf(shelf_pose(0.0));
  const std::vector<Subgoal> subgoals = subgoals_of(make_box(0.0, 0.0), planes);
  const double w = 0.06, h = 0.10;
  // Slot 14: +90° about O y tips the top towards +x over the bottom edge at x = w/2.
  const Subgoal* g = find_slot(subgoals, 14);
  ASSERT_NE(g, nullptr);
  EXPECT_NEAR((g->axis_W - Eigen::Vector3d::UnitY()).norm(), 0, 1e-12);
  EXPECT_NEAR((g->X_WO.translation() - Eigen::Vector3d((w + h) / 2, 0, w / 2)).norm(), 0, 1e-12);
  EXPECT_FALSE(g->against_wall);
  // Slot 12: +90° about O x tips towards -y by (0.04 + 0.10) / 2.
  g = find_slot(subgoals, 12);
  ASSERT_NE(g, nullptr);
  EXPECT_NEAR((g->X_WO.translation() - Eigen::Vector3d(0, -0.07, 0.02)).norm(), 0, 1e-12);
}

TEST(SkillParameters, TipTowardsTheBackWallEndsFlush) {
  const std::vector<EnvironmentPlane> planes = make_shelf(shelf_pose(0.0));
  const ObjectPrimitive box = make_box(0.0, 0.0);
  // Slot 13 (-90° about O x) would put the centre at y = 0.07 with half depth 0.05: 2 cm into
  // the back wall, so it ends with its back face on the wall.
  const Subgoal* g = find_slot(subgoals_of(box, planes), 13);
  ASSERT_NE(g, nullptr);
  EXPECT_TRUE(g->against_wall);
  EXPECT_NEAR((g->X_WO.translation() - Eigen::Vector3d(0, kHalfDepth - 0.05, 0.02)).norm(), 0,
              1e-12);
  EXPECT_NEAR(environment_penetration(box, g->X_WO, planes), 0.0, 1e-12);
}

TEST(SkillParameters, CuboidAgainstTheLeftWall) {
  const std::vector<EnvironmentPlane> planes = make_shelf(shelf_pose(0.0));
  const ObjectPrimitive box = make_box(-kHalfLength + 0.03, 0.0);
  const std::vector<Subgoal> subgoals = subgoals_of(box, planes);
  expect_valid(box, planes, subgoals);
  // Lost: every -x translation (into the wall) and the ±30° turns of ±y translations (a box turned
  // 30° is 0.03 cos 30° + 0.02 sin 30° = 3.6 cm wide from its centre, more than the 3 cm free).
  EXPECT_EQ(slots(subgoals), (std::set<int>{0, 1, 2, 7, 10, 12, 13, 14, 15}));
  // Tipping towards the wall (slot 15, -90° about O y): flush, centre at wall + new half width.
  const Subgoal* g = find_slot(subgoals, 15);
  ASSERT_NE(g, nullptr);
  EXPECT_TRUE(g->against_wall);
  EXPECT_NEAR((g->X_WO.translation() - Eigen::Vector3d(-kHalfLength + 0.05, 0, 0.03)).norm(), 0,
              1e-12);
}

TEST(SkillParameters, RotatedCuboidTranslationsAreItsExtents) {
  const std::vector<EnvironmentPlane> planes = make_shelf(shelf_pose(0.0));
  // Lying on its side and turned 20° about the vertical.
  const Eigen::Matrix3d R_SO = (Eigen::AngleAxisd(20 * kDeg, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  const ObjectPrimitive box = make_object(PrimitiveType::kCuboid, {0.06, 0.04, 0.10},
                                          {0.02, -0.01, 0.02}, R_SO, shelf_pose(0.0));
  const std::vector<Subgoal> subgoals = subgoals_of(box, planes);
  expect_valid(box, planes, subgoals);
  EXPECT_GE(subgoals.size(), 10u);
}

TEST(SkillParameters, StandingCylinder) {
  const std::vector<EnvironmentPlane> planes = make_shelf(shelf_pose(0.0));
  const double r = 0.025, h = 0.08;
  const ObjectPrimitive can =
      make_object(PrimitiveType::kCylinder, {2 * r, 2 * r, h}, {0.0, -0.02, h / 2},
                  Eigen::Matrix3d::Identity(), shelf_pose(0.0));
  const std::vector<Subgoal> subgoals = subgoals_of(can, planes);
  expect_valid(can, planes, subgoals);
  EXPECT_EQ(slots(subgoals), (std::set<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15}));
  // Slot 14: +90° about y_S tips towards +x over the rim point: centre moves by r + h/2.
  const Subgoal* g = find_slot(subgoals, 14);
  ASSERT_NE(g, nullptr);
  EXPECT_NEAR((g->X_WO.translation() - Eigen::Vector3d(r + h / 2, -0.02, r)).norm(), 0, 1e-12);
  EXPECT_EQ(stable_pose(can, g->X_WO), 1);
}

TEST(SkillParameters, LyingCylinderStandsUpTwoWays) {
  const std::vector<EnvironmentPlane> planes = make_shelf(shelf_pose(0.0));
  const double r = 0.025, h = 0.08;
  const Eigen::Matrix3d R_SO =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();  // axis along x
  const ObjectPrimitive can = make_object(PrimitiveType::kCylinder, {2 * r, 2 * r, h},
                                          {0.0, -0.02, r}, R_SO, shelf_pose(0.0));
  const std::vector<Subgoal> subgoals = subgoals_of(can, planes);
  expect_valid(can, planes, subgoals);
  int tips = 0;
  for (const Subgoal& g : subgoals) {
    if (g.kind != SubgoalKind::kRotate90) continue;
    ++tips;
    EXPECT_NEAR(std::abs(g.axis_W.dot(can.X_WO.linear().col(2))), 0.0, 1e-12);
    EXPECT_EQ(stable_pose(can, g.X_WO), 0);
    // Stood on the end cap it tipped over: the centre moves by h/2 + r along the old axis.
    const Eigen::Vector3d moved = g.X_WO.translation() - can.X_WO.translation();
    EXPECT_NEAR(std::abs(moved.x()), h / 2 + r, 1e-12);
    EXPECT_NEAR(moved.z(), h / 2 - r, 1e-12);
  }
  EXPECT_EQ(tips, 2);
  EXPECT_EQ(slots(subgoals).count(14), 0u);
}

TEST(SkillParameters, YawedShelfGivesTheSameSubgoalsInTheShelfFrame) {
  const Eigen::Isometry3d X_WS = shelf_pose(7 * kDeg, {0.3, 0.5, 0.1});
  const Eigen::Matrix3d R_lying =
      Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  struct Case {
    PrimitiveType type;
    Eigen::Vector3d dims, p_SO;
    Eigen::Matrix3d R_SO;
    std::set<int> kept, against_wall;  // derived by hand in the shelf frame
  };
  const Eigen::Vector3d can(0.05, 0.05, 0.08);
  const std::vector<Case> cases = {
      // A box against the left wall (as in CuboidAgainstTheLeftWall).
      {PrimitiveType::kCuboid,
       {0.06, 0.04, 0.10},
       {-0.21, 0.0, 0.05},
       Eigen::Matrix3d::Identity(),
       {0, 1, 2, 7, 10, 12, 13, 14, 15},
       {13, 15}},
      // A can 1.5 cm from the back wall: +y translations hit it, tipping +y ends flush.
      {PrimitiveType::kCylinder,
       can,
       {0.0, 0.06, 0.04},
       Eigen::Matrix3d::Identity(),
       {0, 1, 2, 3, 4, 5, 9, 10, 11, 12, 13, 14, 15},
       {13}},
      // A can lying along x, 2 cm from the right wall: +x leaves the shelf, tipping +x ends flush.
      {PrimitiveType::kCylinder,
       can,
       {0.18, 0.0, 0.025},
       R_lying,
       {3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13},
       {12}}};
  for (const Case& c : cases) {
    const ObjectPrimitive in_S = make_object(c.type, c.dims, c.p_SO, c.R_SO, shelf_pose(0.0));
    const ObjectPrimitive in_W = make_object(c.type, c.dims, c.p_SO, c.R_SO, X_WS);
    const std::vector<Subgoal> a = subgoals_of(in_S, make_shelf(shelf_pose(0.0)));
    const std::vector<Subgoal> b = subgoals_of(in_W, make_shelf(X_WS));
    expect_valid(in_W, make_shelf(X_WS), b);
    EXPECT_EQ(slots(a), c.kept);
    ASSERT_EQ(slots(a), slots(b));
    std::set<int> walled;
    for (const Subgoal& g : b)
      if (g.against_wall) walled.insert(g.slot);
    EXPECT_EQ(walled, c.against_wall);
    for (size_t i = 0; i < a.size(); ++i) {
      SCOPED_TRACE("slot " + std::to_string(a[i].slot));
      const Eigen::Isometry3d X_SO = X_WS.inverse() * b[i].X_WO;
      EXPECT_NEAR((X_SO.matrix() - a[i].X_WO.matrix()).norm(), 0, 1e-9);
      EXPECT_NEAR((X_WS.linear().transpose() * b[i].axis_W - a[i].axis_W).norm(), 0, 1e-9);
      EXPECT_EQ(a[i].against_wall, b[i].against_wall);
    }
  }
}

TEST(EnvironmentPenetration, MatchesSampledSurfaces) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 40; ++trial) {
    const PrimitiveType type = trial % 2 ? PrimitiveType::kCylinder : PrimitiveType::kCuboid;
    const Eigen::Vector3d dims(0.05 + 0.02 * u(rng), 0.05 + 0.02 * u(rng), 0.08 + 0.03 * u(rng));
    ObjectPrimitive o;
    o.type = type;
    o.dimensions =
        type == PrimitiveType::kCylinder ? Eigen::Vector3d(dims.x(), dims.x(), dims.z()) : dims;
    o.X_WO.linear() =
        Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    o.X_WO.translation() = 0.05 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    // One tilted wall with a huge patch (no floor: the centre rule does not apply).
    EnvironmentPlane wall;
    wall.role = PlaneRole::kBackWall;
    wall.normal_W = Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
    wall.offset = 0.02 * u(rng);
    wall.centre_W = wall.offset * wall.normal_W;
    wall.axis_u_W = wall.normal_W.unitOrthogonal();
    wall.axis_v_W = wall.normal_W.cross(wall.axis_u_W);
    wall.half_size = Eigen::Vector2d(10, 10);
    double depth = -1e9;
    for (const Eigen::Vector3d& p : hull_points(o, o.X_WO))
      depth = std::max(depth, wall.offset - wall.normal_W.dot(p));
    const std::vector<EnvironmentPlane> planes{wall};
    const double got = environment_penetration(o, o.X_WO, planes);
    EXPECT_GE(got, depth - 1e-12);
    EXPECT_NEAR(got, depth, type == PrimitiveType::kCuboid ? 1e-12 : 1e-6);
  }
}

TEST(EnvironmentPenetration, ClearancePatchesAndLeavingTheFloor) {
  const std::vector<EnvironmentPlane> planes = make_shelf(shelf_pose(0.0));
  // Resting box 1 cm from the left wall: the floor is touched, so the largest value is 0.
  ObjectPrimitive box = make_box(-kHalfLength + 0.04, 0.0);
  EXPECT_NEAR(environment_penetration(box, box.X_WO, planes), 0.0, 1e-12);
  // Lifted 2 cm: the clearance, the nearest plane being the floor or the left wall at 1 cm.
  Eigen::Isometry3d X = box.X_WO;
  X.translation().z() += 0.02;
  EXPECT_NEAR(environment_penetration(box, X, planes), -0.01, 1e-12);
  // Pushed 1 cm into the left wall.
  X = box.X_WO;
  X.translation().x() -= 0.02;
  EXPECT_NEAR(environment_penetration(box, X, planes), 0.01, 1e-12);
  // Above the left wall's patch (far above the shelf): the wall does not count, only the floor.
  X = box.X_WO;
  X.translation() += Eigen::Vector3d(-0.02, 0, 0.5);
  EXPECT_NEAR(environment_penetration(box, X, planes), -0.5, 1e-12);
  // Its centre in front of the floor's patch: positive, the distance outside.
  X = box.X_WO;
  X.translation().y() = -kHalfDepth - 0.01;
  EXPECT_NEAR(environment_penetration(box, X, planes), 0.01, 1e-12);
}

TEST(ContactPoints, CuboidGrid) {
  const ObjectPrimitive box = make_box(0, 0);
  std::vector<RobotContactPoint> contacts;
  ASSERT_TRUE(generate_contact_points(box, contacts).is_ok());
  ASSERT_EQ(contacts.size(), 24u);
  const Eigen::Vector3d h = 0.5 * box.dimensions;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::vector<int> per_face(6, 0);
  for (const RobotContactPoint& c : contacts) {
    const int k = c.face / 2;
    const double sign = c.face % 2 ? -1.0 : 1.0;
    ++per_face[c.face];
    EXPECT_NEAR((c.n_O - sign * Eigen::Vector3d::Unit(k)).norm(), 0, 1e-15);
    EXPECT_NEAR(c.p_OC(k), sign * h(k), 1e-15);
    for (int i = 0; i < 3; ++i)
      if (i != k) {
        EXPECT_NEAR(std::abs(c.p_OC(i)), 0.5 * h(i), 1e-15);  // ±1/4 of the side
      }
    sum += c.p_OC;
  }
  EXPECT_EQ(per_face, std::vector<int>(6, 4));
  EXPECT_NEAR(sum.norm(), 0, 1e-14);
}

TEST(ContactPoints, CylinderGrid) {
  const double r = 0.03, h = 0.1;
  ObjectPrimitive can;
  can.type = PrimitiveType::kCylinder;
  can.dimensions = Eigen::Vector3d(2 * r, 2 * r, h);
  std::vector<RobotContactPoint> contacts;
  ASSERT_TRUE(generate_contact_points(can, contacts).is_ok());
  ASSERT_EQ(contacts.size(), 46u);
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::vector<int> per_face(3, 0);
  std::set<long> heights;
  for (const RobotContactPoint& c : contacts) {
    ++per_face[c.face];
    sum += c.p_OC;
    EXPECT_NEAR(c.n_O.norm(), 1.0, 1e-15);
    if (c.face == 0) {
      EXPECT_NEAR(std::hypot(c.p_OC.x(), c.p_OC.y()), r, 1e-15);
      EXPECT_NEAR((c.n_O - Eigen::Vector3d(c.p_OC.x(), c.p_OC.y(), 0) / r).norm(), 0, 1e-14);
      EXPECT_LT(std::abs(c.p_OC.z()), h / 2);
      heights.insert(std::lround(c.p_OC.z() / h * 8));
    } else {
      const double sign = c.face == 1 ? 1.0 : -1.0;
      EXPECT_NEAR(c.p_OC.z(), sign * h / 2, 1e-15);
      EXPECT_LE(std::hypot(c.p_OC.x(), c.p_OC.y()), r / 2 + 1e-15);
      EXPECT_NEAR((c.n_O - sign * Eigen::Vector3d::UnitZ()).norm(), 0, 1e-15);
    }
  }
  EXPECT_EQ(per_face, (std::vector<int>{32, 7, 7}));
  EXPECT_EQ(heights, (std::set<long>{-3, -1, 1, 3}));
  EXPECT_NEAR(sum.norm(), 0, 1e-14);
}

TEST(SkillParameters, ParametersAndTypeNames) {
  const std::vector<EnvironmentPlane> planes = make_shelf(shelf_pose(0.0));
  const ObjectPrimitive box = make_box(-kHalfLength + 0.03, 0.0);  // touching the left wall
  std::vector<HfvcParameter> params;
  ASSERT_TRUE(generate_parameters(box, planes, ParameterOptions{}, params).is_ok());
  const std::vector<Subgoal> subgoals = subgoals_of(box, planes);
  ASSERT_EQ(params.size(), subgoals.size() * 24);
  for (size_t i = 0; i < params.size(); ++i) {
    EXPECT_EQ(params[i].subgoal_index, static_cast<int>(i / 24));
    EXPECT_EQ(params[i].contact_index, static_cast<int>(i % 24));
    EXPECT_EQ(params[i].subgoal.slot, subgoals[i / 24].slot);
  }
  // Names by (slot, face): faces +x 0, -y 3, +z 4.
  const auto name = [&](int slot, int face) {
    for (const HfvcParameter& p : params)
      if (p.subgoal.slot == slot && p.contact.face == face) return parameter_type_name(p);
    return std::string("missing");
  };
  // The appendix's verbs: push when the contact normal is within 45° of the motion, slide when it
  // is more orthogonal, pivot for a planar rotation, topple for a new stable pose.
  EXPECT_EQ(name(7, 3), "front-push");    // +y, pushed from the front face
  EXPECT_EQ(name(10, 4), "top-slide");    // -y, dragged from the top
  EXPECT_EQ(name(1, 0), "side-push");     // +x, normal along the motion (a pull; types ignore sign)
  EXPECT_EQ(name(1, 3), "front-slide");   // +x, dragged from the front face
  EXPECT_EQ(name(2, 3), "front-pivot");   // +x with +30° about z
  EXPECT_EQ(name(15, 4), "top-topple");   // tipped against the left wall
  EXPECT_EQ(name(14, 0), "side-topple");  // tipped towards +x, into free space
  EXPECT_EQ(name(13, 3), "front-topple");  // tipped against the back wall
}

TEST(SkillParameters, ADividerIsASlabNotAHalfSpace) {
  // A middle wall 15 mm thick at x = 0: a box left of it is behind the divider's right face, which
  // must not count as penetrating it; moves into the slab must.
  const Eigen::Isometry3d X_WS = shelf_pose(0.0);
  std::vector<EnvironmentPlane> planes = make_shelf(X_WS);
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(),
                        Z = Eigen::Vector3d::UnitZ();
  planes.push_back(plane_S(PlaneRole::kMiddleWall, -X, {-0.0075, 0, kHalfHeight}, Y, Z, kHalfDepth,
                           kHalfHeight, X_WS));
  planes.push_back(plane_S(PlaneRole::kMiddleWall, X, {0.0075, 0, kHalfHeight}, Y, Z, kHalfDepth,
                           kHalfHeight, X_WS));
  const ObjectPrimitive box = make_box(-0.07, 0.0);  // 6 cm wide: its right face at x = −0.04
  EXPECT_NEAR(environment_penetration(box, box.X_WO, planes), 0.0, 1e-12);  // resting on the floor
  Eigen::Isometry3d X_WO = box.X_WO;
  X_WO.translation().x() = 0.0;                                           // straddling it
  EXPECT_NEAR(environment_penetration(box, X_WO, planes), 0.015, 1e-12);  // the whole slab
  X_WO.translation().x() = -0.0375 + 0.01;                                // 1 cm into the divider
  EXPECT_NEAR(environment_penetration(box, X_WO, planes), 0.01, 1e-12);
  std::vector<Subgoal> subgoals;
  ASSERT_TRUE(generate_subgoals(box, planes, ParameterOptions{}, subgoals).is_ok());
  bool has_minus_x = false, has_plus_x = false;
  for (const Subgoal& g : subgoals) {
    has_minus_x |= g.slot == 4;
    has_plus_x |= g.slot == 1;
  }
  EXPECT_TRUE(has_minus_x);  // away from the divider
  EXPECT_FALSE(has_plus_x);  // 6 cm to the right runs into it
}

TEST(SkillParameters, StablePoseLabels) {
  ObjectPrimitive box = make_box(0, 0);
  EXPECT_EQ(stable_pose(box, box.X_WO), 4);  // +z up
  const auto turned = [](const Eigen::Vector3d& axis, double angle) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(angle, axis).toRotationMatrix();
    return X;
  };
  EXPECT_EQ(stable_pose(box, turned(Eigen::Vector3d::UnitX(), M_PI)), 5);
  EXPECT_EQ(stable_pose(box, turned(Eigen::Vector3d::UnitY(), -M_PI / 2)), 0);  // +x up
  EXPECT_EQ(stable_pose(box, turned(Eigen::Vector3d::UnitX(), M_PI / 2)), 2);   // +y up
  EXPECT_EQ(stable_pose(box, turned(Eigen::Vector3d::UnitX(), -M_PI / 2)), 3);  // -y up
  box.type = PrimitiveType::kCylinder;
  EXPECT_EQ(stable_pose(box, turned(Eigen::Vector3d::UnitX(), 40 * kDeg)), 0);
  EXPECT_EQ(stable_pose(box, turned(Eigen::Vector3d::UnitX(), 50 * kDeg)), 1);
  EXPECT_EQ(stable_pose(box, turned(Eigen::Vector3d::UnitX(), 170 * kDeg)), 0);
}

TEST(SkillParameters, BadInputIsNamed) {
  const std::vector<EnvironmentPlane> planes = make_shelf(shelf_pose(0.0));
  const auto message = [&](const ObjectPrimitive& o, const std::vector<EnvironmentPlane>& p,
                           const ParameterOptions& options = {}) {
    std::vector<Subgoal> out(3);
    const logs::Status s = generate_subgoals(o, p, options, out);
    EXPECT_FALSE(s.is_ok());
    EXPECT_TRUE(out.empty());
    std::vector<HfvcParameter> params(2);
    EXPECT_EQ(generate_parameters(o, p, options, params).message(), s.message());
    EXPECT_TRUE(params.empty());
    return s.message();
  };
  const auto has = [](const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
  };
  ObjectPrimitive box = make_box(0, 0);
  box.dimensions.y() = 0.0;
  EXPECT_TRUE(has(message(box, planes), "primitive.dimensions must be positive"));
  std::vector<RobotContactPoint> contacts;
  EXPECT_TRUE(has(generate_contact_points(box, contacts).message(), "primitive.dimensions"));
  box.dimensions.y() = INFINITY;
  EXPECT_TRUE(has(message(box, planes), "primitive.dimensions is not finite"));
  box = make_box(0, 0);
  box.X_WO.translation().x() = NAN;
  EXPECT_TRUE(has(message(box, planes), "primitive.X_WO is not finite"));
  EXPECT_TRUE(std::isinf(environment_penetration(box, box.X_WO, planes)));
  box = make_box(0, 0);
  box.X_WO.linear() *= 2.0;
  EXPECT_TRUE(has(message(box, planes), "primitive.X_WO rotation"));
  box = make_box(0, 0);
  EXPECT_TRUE(has(message(box, {planes.begin() + 1, planes.end()}), "no floor plane"));
  ParameterOptions options;
  options.intersection_tolerance = -1.0;
  EXPECT_TRUE(has(message(box, planes, options), "options.intersection_tolerance"));
}

// The goal-directed topples, against closed-form geometry and B.1's own tips. A 6 × 4 × 10 cm box
// standing, its goal lying on its 4 cm side at a 30° yaw: tipped back over either end, the goal
// stands h/2 + t/2 = 7 cm along its long axis from where it lies, 5 cm up; tipped over a long
// edge it would lie on its 6 cm side, another stable pose, so only those two come back. From
// either, one of B.1's own tips lands on the goal (over the box's symmetries), and
// goal_topple_subgoals offers that tip there and a slide towards the other.
TEST(GoalTopples, ABoxStandsAQuarterTurnFromItsLyingGoalAndTipsOntoIt) {
  const std::vector<EnvironmentPlane> planes = make_shelf(shelf_pose(0.0));
  const ObjectPrimitive box = make_box(0.12, 0.0);
  Eigen::Isometry3d X_Wg = Eigen::Isometry3d::Identity();
  X_Wg.linear() = (Eigen::AngleAxisd(30 * kDeg, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  X_Wg.translation() = Eigen::Vector3d(-0.05, 0.0, 0.02);
  const Eigen::Vector3d along = X_Wg.linear().col(2);  // the long axis, level
  ASSERT_NEAR(along.z(), 0.0, 1e-12);
  const std::vector<PreTopplePose> before = pre_topple_poses(box, X_Wg, planes, {});
  ASSERT_EQ(before.size(), 2u);
  const auto same_box = [](const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
    const Eigen::Matrix3d D = A.transpose() * B;  // a symmetry: diagonal ±1, determinant 1
    return (D.cwiseAbs() - Eigen::Matrix3d::Identity()).norm() < 1e-9;
  };
  std::set<int> sides;
  for (const PreTopplePose& p : before) {
    EXPECT_EQ(stable_pose(box, p.X_WO) / 2, 2);  // standing: O z vertical
    const Eigen::Vector3d d = p.X_WO.translation() - X_Wg.translation();
    EXPECT_NEAR(d.z(), 0.05 - 0.02, 1e-12);
    EXPECT_NEAR((d - d.z() * Eigen::Vector3d::UnitZ()).cross(along).norm(), 0.0, 1e-12);
    EXPECT_NEAR(std::abs(d.dot(along)), 0.05 + 0.02, 1e-12);
    sides.insert(d.dot(along) > 0 ? 1 : -1);
    ObjectPrimitive there = box;
    there.X_WO = p.X_WO;
    int landing = 0;
    for (const Subgoal& g : subgoals_of(there, planes))
      if (g.kind == SubgoalKind::kRotate90 &&
          (g.X_WO.translation() - X_Wg.translation()).norm() < 1e-9 &&
          same_box(g.X_WO.linear(), X_Wg.linear()))
        ++landing;
    EXPECT_EQ(landing, 1) << "B.1's tips from a pre-topple pose miss the goal";
    std::vector<Subgoal> offered;
    goal_topple_subgoals(there, X_Wg, planes, {}, {}, offered);
    ASSERT_EQ(offered.size(), 2u);
    const auto topple = std::find_if(offered.begin(), offered.end(),
                                     [](const Subgoal& g) { return g.slot == kGoalToppleSlot; });
    ASSERT_NE(topple, offered.end());
    EXPECT_EQ(topple->kind, SubgoalKind::kRotate90);
    EXPECT_NEAR((topple->X_WO.translation() - X_Wg.translation()).norm(), 0.0, 1e-9);
    EXPECT_TRUE(same_box(topple->X_WO.linear(), X_Wg.linear()));
  }
  EXPECT_EQ(sides.size(), 2u);
  // From the start, 12 cm and more away: a slide towards each, in the start's stable pose, turned
  // by the goal's 30° yaw (a standing box's symmetries leave no nearer turn), at most 15 cm long.
  std::vector<Subgoal> offered;
  goal_topple_subgoals(box, X_Wg, planes, {}, {}, offered);
  ASSERT_EQ(offered.size(), 2u);
  std::set<int> slot_set;
  for (const Subgoal& g : offered) {
    slot_set.insert(g.slot);
    EXPECT_TRUE(goal_directed_slot(g.slot));
    EXPECT_EQ(g.kind, SubgoalKind::kTranslate);
    EXPECT_EQ(stable_pose(box, g.X_WO) / 2, 2);
    const Eigen::Vector3d to =
        before[g.slot - kFirstGoalApproachSlot].X_WO.translation() - box.X_WO.translation();
    EXPECT_NEAR(g.translation_W.normalized().dot(to.normalized()), 1.0, 1e-9);
    EXPECT_NEAR(g.translation_W.norm(), std::min(to.norm(), GoalSubgoalOptions{}.max_distance),
                1e-9);
    if (to.norm() <= GoalSubgoalOptions{}.max_distance) {
      EXPECT_NEAR(std::abs(g.planar_rotation), 30 * kDeg, 1e-9);
    }
  }
  EXPECT_EQ(slot_set, (std::set<int>{kFirstGoalApproachSlot, kFirstGoalApproachSlot + 1}));
  // A goal in the start's stable pose has none; nor does a non-finite one.
  Eigen::Isometry3d standing = box.X_WO;
  standing.translation().x() = -0.1;
  EXPECT_TRUE(pre_topple_poses(box, standing, planes, {}).empty());
  Eigen::Isometry3d bad = X_Wg;
  bad.translation().x() = std::nan("");
  EXPECT_TRUE(pre_topple_poses(box, bad, planes, {}).empty());
}

// A standing can whose goal lies at a 30° yaw (B.1 tips a standing cylinder along the shelf's axes
// only, so no B.1 tip lands there): the pre-topple poses stand on either cap, h/2 + r along the
// goal's axis from it; there, the goal-directed tip lands on the goal. Against the back wall the
// pre-topple pose behind the goal is inside the wall and is not offered.
TEST(GoalTopples, ACanStoodAtEitherEndTipsOntoItsLyingGoal) {
  const std::vector<EnvironmentPlane> planes = make_shelf(shelf_pose(0.0));
  const double r = 0.025, h = 0.08;
  const ObjectPrimitive can =
      make_object(PrimitiveType::kCylinder, {2 * r, 2 * r, h}, {0.12, 0.0, h / 2},
                  Eigen::Matrix3d::Identity(), shelf_pose(0.0));
  const auto lying_at = [&](double yaw, const Eigen::Vector3d& c) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                  Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitX()))
                     .toRotationMatrix();
    X.translation() = c;
    return X;
  };
  const Eigen::Isometry3d X_Wg = lying_at(30 * kDeg, {-0.06, -0.01, r});
  const Eigen::Vector3d along = X_Wg.linear().col(2);
  const std::vector<PreTopplePose> before = pre_topple_poses(can, X_Wg, planes, {});
  ASSERT_EQ(before.size(), 2u);
  for (const PreTopplePose& p : before) {
    EXPECT_EQ(stable_pose(can, p.X_WO), 0);
    const Eigen::Vector3d d = p.X_WO.translation() - X_Wg.translation();
    EXPECT_NEAR(d.z(), h / 2 - r, 1e-12);
    EXPECT_NEAR(std::abs(d.dot(along)), h / 2 + r, 1e-12);
    ObjectPrimitive there = can;
    there.X_WO = p.X_WO;
    for (const Subgoal& g : subgoals_of(there, planes)) {
      if (g.kind == SubgoalKind::kRotate90) {
        EXPECT_GT((g.X_WO.translation() - X_Wg.translation()).norm(), 0.01);
      }
    }
    std::vector<Subgoal> offered;
    goal_topple_subgoals(there, X_Wg, planes, {}, {}, offered);
    const auto topple = std::find_if(offered.begin(), offered.end(),
                                     [](const Subgoal& g) { return g.slot == kGoalToppleSlot; });
    ASSERT_NE(topple, offered.end());
    EXPECT_NEAR((topple->X_WO.translation() - X_Wg.translation()).norm(), 0.0, 1e-9);
    EXPECT_NEAR(std::abs(topple->X_WO.linear().col(2).dot(along)), 1.0, 1e-9);
    // Slightly off the pre-topple pose (4 mm), the tip lands as far off the goal, not on it.
    there.X_WO.translation() += Eigen::Vector3d(0.004, 0.0, 0.0);
    offered.clear();
    goal_topple_subgoals(there, X_Wg, planes, {}, {}, offered);
    const auto near = std::find_if(offered.begin(), offered.end(),
                                   [](const Subgoal& g) { return g.slot == kGoalToppleSlot; });
    ASSERT_NE(near, offered.end());
    EXPECT_NEAR((near->X_WO.translation() - X_Wg.translation()).norm(), 0.004, 1e-9);
  }
  // Lying across the shelf 5 mm from the back wall: standing behind it is inside the wall.
  const Eigen::Isometry3d at_wall = lying_at(0.0, {0.0, kHalfDepth - h / 2 - 0.005, r});
  const std::vector<PreTopplePose> one = pre_topple_poses(can, at_wall, planes, {});
  ASSERT_EQ(one.size(), 1u);
  EXPECT_LT(one[0].X_WO.translation().y(), at_wall.translation().y());
}

}  // namespace
}  // namespace pivot
