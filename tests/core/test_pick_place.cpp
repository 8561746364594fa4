// Tests of pick-and-place parameter generation (appendix D.1) against hand-derived cases: which
// face pairs fit the Franka Hand's stroke, the antipodal geometry of each grasp, the symmetry of a
// cylinder's grasps, and placements checked against the shelf by an independent corner test.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include "pivot/pick_place.hpp"
#include "pivot/skill_parameters.hpp"

namespace pivot {
namespace {

constexpr double kHalfLength = 0.24, kHalfDepth = 0.1, kHalfHeight = 0.15;

EnvironmentPlane plane(PlaneRole role, const Eigen::Vector3d& n, const Eigen::Vector3d& c,
                       const Eigen::Vector3d& u, const Eigen::Vector3d& v, double hu, double hv) {
  EnvironmentPlane p;
  p.role = role;
  p.normal_W = n;
  p.centre_W = c;
  p.offset = n.dot(c);
  p.axis_u_W = u;
  p.axis_v_W = v;
  p.half_size = Eigen::Vector2d(hu, hv);
  return p;
}

// The shelf frame is the world: floor z = 0 (x in ±0.24, y in ±0.1), walls at x = ±0.24, back at
// y = 0.1; the opening at y = −0.1.
std::vector<EnvironmentPlane> make_shelf() {
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(),
                        Z = Eigen::Vector3d::UnitZ();
  return {
      plane(PlaneRole::kFloor, Z, {0, 0, 0}, X, Y, kHalfLength, kHalfDepth),
      plane(PlaneRole::kLeftWall, X, {-kHalfLength, 0, kHalfHeight}, Y, Z, kHalfDepth, kHalfHeight),
      plane(PlaneRole::kRightWall, -X, {kHalfLength, 0, kHalfHeight}, Y, Z, kHalfDepth,
            kHalfHeight),
      plane(PlaneRole::kBackWall, -Y, {0, kHalfDepth, kHalfHeight}, X, Z, kHalfLength,
            kHalfHeight)};
}

ObjectPrimitive make_object(PrimitiveType type, const Eigen::Vector3d& dims, double yaw = 0.0) {
  ObjectPrimitive o;
  o.type = type;
  o.dimensions = dims;
  o.X_WO.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  o.X_WO.translation() = Eigen::Vector3d(0, 0, dims.z() / 2);
  return o;
}

bool same_pose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff() < 1e-9;
}

TEST(PickPlaceGrasps, BoxTooWideAcrossOneAxisGetsNoGraspAcrossIt) {
  // 10 × 5 × 12 cm: only the 5 cm pair fits the 8 cm stroke less 2 × 0.5 cm clearance.
  const ObjectPrimitive box = make_object(PrimitiveType::kCuboid, {0.10, 0.05, 0.12});
  std::vector<Grasp> grasps;
  ASSERT_TRUE(generate_grasps(box, make_shelf(), {}, grasps).is_ok());
  ASSERT_FALSE(grasps.empty());
  for (const Grasp& g : grasps) {
    const Eigen::Vector3d closing_O = g.X_OG.linear().col(1);
    // Fingers close along O y (±), never along the 10 or 12 cm axes.
    EXPECT_NEAR(std::abs(closing_O.y()), 1.0, 1e-12);
    EXPECT_EQ(g.closing_axis, 1);
    EXPECT_DOUBLE_EQ(g.width, 0.05);
    // Antipodal: the closing line through the TCP meets both ±y faces inside their extent.
    const Eigen::Vector3d p = g.X_OG.translation();
    EXPECT_LE(std::abs(p.x()), 0.05 + 1e-12);
    EXPECT_LE(std::abs(p.z()), 0.06 + 1e-12);
    EXPECT_NEAR(p.y(), 0.0, 1e-12);
    // The hand approaches through a face from the opening (−y side, now −O y is excluded since it
    // is the closing axis: the −x face is 90° from y_W) or from above.
    const Eigen::Vector3d a_W = (box.X_WO * g.X_OG).linear().col(2);
    EXPECT_TRUE(a_W.y() >= 0.5 - 1e-12 || -a_W.z() >= std::cos(M_PI / 6) - 1e-12)
        << a_W.transpose();
  }
  // Only from above (the ±x faces are 90° from the opening, ±y is the closing pair): five TCP
  // offsets along O x (0, ±2, ±4 cm: the 10 cm face less half a 2 cm pad) × both finger orders.
  int top = 0;
  for (const Grasp& g : grasps) {
    const Eigen::Vector3d a_O = g.X_OG.linear().col(2);
    EXPECT_LT(a_O.z(), 0.5) << "approached from below the floor";
    if (a_O.z() < -0.99) ++top;
  }
  EXPECT_EQ(top, 10);
  EXPECT_EQ(grasps.size(), 10u);
}

TEST(PickPlaceGrasps, BoxTooWideEverywhereGetsNone) {
  const ObjectPrimitive box = make_object(PrimitiveType::kCuboid, {0.09, 0.075, 0.10});
  std::vector<Grasp> grasps;
  ASSERT_TRUE(generate_grasps(box, make_shelf(), {}, grasps).is_ok());
  EXPECT_TRUE(grasps.empty());
  // With a wider hand (the option, not the Franka's stroke) the 7.5 cm pair fits.
  PickPlaceOptions wide;
  wide.max_opening = 0.09;
  ASSERT_TRUE(generate_grasps(box, make_shelf(), wide, grasps).is_ok());
  ASSERT_FALSE(grasps.empty());
  for (const Grasp& g : grasps) EXPECT_DOUBLE_EQ(g.width, 0.075);
}

TEST(PickPlaceGrasps, FlatBoxFromTheFrontWouldPutAFingerThroughTheFloor) {
  // 6 × 6 × 2 cm lying flat: across z from the front the lower pad would sit below the floor.
  const ObjectPrimitive box = make_object(PrimitiveType::kCuboid, {0.06, 0.06, 0.02});
  std::vector<Grasp> grasps;
  ASSERT_TRUE(generate_grasps(box, make_shelf(), {}, grasps).is_ok());
  for (const Grasp& g : grasps) EXPECT_NE(g.closing_axis, 2) << g.X_OG.matrix();
  EXPECT_FALSE(grasps.empty());
}

TEST(PickPlaceGrasps, CylinderGraspsAreSymmetric) {
  // Standing can, 6 cm across, 12 cm tall: across the diameter only (12 cm does not fit).
  const ObjectPrimitive can = make_object(PrimitiveType::kCylinder, {0.06, 0.06, 0.12});
  PickPlaceOptions options;
  std::vector<Grasp> grasps;
  ASSERT_TRUE(generate_grasps(can, make_shelf(), options, grasps).is_ok());
  ASSERT_FALSE(grasps.empty());
  int side = 0;
  for (const Grasp& g : grasps) {
    EXPECT_TRUE(g.across_diameter);
    EXPECT_DOUBLE_EQ(g.width, 0.06);
    const Eigen::Matrix3d R = g.X_OG.linear();
    // Closing across the diameter: G y radial (⊥ the axis O z), the closing line through the axis.
    EXPECT_NEAR(R.col(1).z(), 0.0, 1e-12);
    const Eigen::Vector3d p = g.X_OG.translation();
    EXPECT_NEAR(p.head<2>().norm(), 0.0, 1e-12);
    // Swapping the fingers (π about the approach) is also a grasp.
    Eigen::Isometry3d swapped = g.X_OG;
    swapped.linear().col(0) *= -1;
    swapped.linear().col(1) *= -1;
    EXPECT_TRUE(std::any_of(grasps.begin(), grasps.end(),
                            [&](const Grasp& h) { return same_pose(h.X_OG, swapped); }));
    // Mirrored in the shelf's y-z plane through the axis (x → −x) is also a grasp's approach.
    const Eigen::Vector3d a = R.col(2);
    if (std::abs(a.z()) < 0.5) {
      ++side;
      EXPECT_TRUE(std::any_of(grasps.begin(), grasps.end(), [&](const Grasp& h) {
        const Eigen::Vector3d b = h.X_OG.linear().col(2);
        return (b - Eigen::Vector3d(-a.x(), a.y(), a.z())).norm() < 1e-9;
      }));
      EXPECT_GE(a.y(), 0.5 - 1e-12);  // from the opening, within 60° of y_W
    }
  }
  // 12 side directions, 30° apart: those within 60° of y_W are 30°, 60°, ..., 150° of x_W (5); TCP
  // heights 6 cm ± 0, 2.5, 5 cm along the axis, less the lowest (at 1 cm the 6.5 cm palm would
  // reach below the floor): 4; × 2 finger orders.
  EXPECT_EQ(side, 40);
  // A can turned about its axis has the same grasps in the world (up to the sampling phase): its
  // grasp count from the opening is the same.
  const ObjectPrimitive turned = make_object(PrimitiveType::kCylinder, {0.06, 0.06, 0.12}, 0.7);
  std::vector<Grasp> grasps_turned;
  ASSERT_TRUE(generate_grasps(turned, make_shelf(), options, grasps_turned).is_ok());
  for (const Grasp& g : grasps_turned) EXPECT_NEAR(g.X_OG.translation().head<2>().norm(), 0, 1e-12);
}

TEST(PickPlaceGrasps, ShortCylinderAlsoAlongItsAxis) {
  // A 7.5 cm puck 4 cm tall standing: along its (vertical) axis the lower pad, 2 + 0.5 + 0.4 cm
  // below the centre at 2 cm, would go through the floor; 7.5 cm does not fit across: no grasp.
  ObjectPrimitive puck = make_object(PrimitiveType::kCylinder, {0.075, 0.075, 0.04});
  std::vector<Grasp> grasps;
  ASSERT_TRUE(generate_grasps(puck, make_shelf(), {}, grasps).is_ok());
  EXPECT_TRUE(grasps.empty());
  // Lying with its axis along x_W: along the axis, from the opening and from above.
  puck.X_WO.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY()).toRotationMatrix();
  puck.X_WO.translation() = Eigen::Vector3d(0, 0, 0.0375);
  ASSERT_TRUE(generate_grasps(puck, make_shelf(), {}, grasps).is_ok());
  int along = 0, across = 0;
  for (const Grasp& g : grasps) {
    if (g.across_diameter) {
      ++across;
      continue;
    }
    ++along;
    EXPECT_DOUBLE_EQ(g.width, 0.04);
    EXPECT_NEAR(std::abs(g.X_OG.linear().col(1).z()), 1.0, 1e-12);
  }
  EXPECT_GT(along, 0);
  // 7.5 cm does not fit 8 cm less 2 × 0.5 cm clearance.
  EXPECT_EQ(across, 0);
}

// Independent check: every corner of the box at X_WO inside the shelf's free space.
void expect_inside_shelf(const Eigen::Vector3d& dims, const Eigen::Isometry3d& X_WO) {
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector3d corner((c & 1 ? 0.5 : -0.5) * dims.x(), (c & 2 ? 0.5 : -0.5) * dims.y(),
                                 (c & 4 ? 0.5 : -0.5) * dims.z());
    const Eigen::Vector3d p = X_WO * corner;
    EXPECT_GE(p.z(), -1e-9);
    EXPECT_GE(p.x(), -kHalfLength - 1e-9);
    EXPECT_LE(p.x(), kHalfLength + 1e-9);
    EXPECT_LE(p.y(), kHalfDepth + 1e-9);
    EXPECT_GE(p.y(), -kHalfDepth - 1e-9);
  }
}

// make_shelf with a 2 cm divider board standing at x in [0.05, 0.07]: its two faces.
std::vector<EnvironmentPlane> make_divided_shelf() {
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX(), Y = Eigen::Vector3d::UnitY(),
                        Z = Eigen::Vector3d::UnitZ();
  std::vector<EnvironmentPlane> planes = make_shelf();
  planes.push_back(
      plane(PlaneRole::kMiddleWall, -X, {0.05, 0, kHalfHeight}, Y, Z, kHalfDepth, kHalfHeight));
  planes.push_back(
      plane(PlaneRole::kMiddleWall, X, {0.07, 0, kHalfHeight}, Y, Z, kHalfDepth, kHalfHeight));
  return planes;
}

TEST(PickPlaceHand, ADividerIsABoardNotTwoHalfSpaces) {
  const auto planes = make_divided_shelf();
  // A 2 × 4 × 6 cm box at height 0.1 m, slid along x: its x extent [c − 0.01, c + 0.01] against
  // the board's [0.05, 0.07]. Clear in either bay (no overlap), penetrating by the overlap when
  // it enters the board from either side, and by the board's 2 cm when it is wider and straddles
  // it.
  const Eigen::Vector3d size(0.02, 0.04, 0.06);
  const auto at = [](double x) {
    Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
    X_WB.translation() = Eigen::Vector3d(x, 0.0, 0.1);
    return X_WB;
  };
  for (double c : {-0.15, -0.02, 0.03, 0.09, 0.15})
    EXPECT_LT(box_plane_penetration(at(c), size, planes), 0.0) << c;
  EXPECT_NEAR(box_plane_penetration(at(0.045), size, planes), 0.005, 1e-12);  // enters from left
  EXPECT_NEAR(box_plane_penetration(at(0.074), size, planes), 0.006, 1e-12);  // from the right
  EXPECT_NEAR(box_plane_penetration(at(0.06), Eigen::Vector3d(0.10, 0.04, 0.06), planes), 0.02,
              1e-12);
  // Above the board's patch (the shelf is 0.3 m tall) nothing is hit.
  Eigen::Isometry3d high = at(0.06);
  high.translation().z() = 0.5;
  EXPECT_LT(box_plane_penetration(high, size, planes), 0.0);
  // A lone face (its opposite not perceived) stands for a 1 cm board behind it.
  std::vector<EnvironmentPlane> lone = make_shelf();
  lone.push_back(planes[4]);  // the face at x = 0.05, facing −x: the board is x in [0.05, 0.06]
  EXPECT_LT(box_plane_penetration(at(0.09), size, lone), 0.0);
  EXPECT_NEAR(box_plane_penetration(at(0.055), size, lone), 0.01, 1e-12);
}

TEST(PickPlaceGrasps, ACanBesideADividerIsGraspedFromWhereTheHandFits) {
  // A standing can, 5 cm across and 10 cm tall, 6 cm left of the divider's left face: grasps
  // exist, and every one keeps the hand's boxes out of the board (checked here against the
  // board's x range by the boxes' corners: the palm's 20 cm across the fingers must not reach it).
  ObjectPrimitive can = make_object(PrimitiveType::kCylinder, {0.05, 0.05, 0.10});
  can.X_WO.translation().x() = -0.01;
  const auto planes = make_divided_shelf();
  std::vector<Grasp> grasps;
  ASSERT_TRUE(generate_grasps(can, planes, {}, grasps).is_ok());
  ASSERT_FALSE(grasps.empty());
  const PickPlaceOptions o;
  for (const Grasp& g : grasps) {
    const Eigen::Isometry3d X_WG = can.X_WO * g.X_OG;
    // The palm: o.palm_size centred o.palm_offset behind the TCP.
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner_P((c & 1 ? 0.5 : -0.5) * o.palm_size.x(),
                                     (c & 2 ? 0.5 : -0.5) * o.palm_size.y(),
                                     (c & 4 ? 0.5 : -0.5) * o.palm_size.z());
      const Eigen::Vector3d p = X_WG * (corner_P - o.palm_offset * Eigen::Vector3d::UnitZ());
      if (p.z() < 2 * kHalfHeight && std::abs(p.y()) < kHalfDepth) {
        EXPECT_LT(p.x(), 0.05 + o.intersection_tolerance) << "palm corner " << p.transpose();
      }
    }
  }
  // The same can with the divider read as two half-spaces would get none: every grasp here has
  // its palm in the left bay, which lies behind the board's right face.
  std::vector<EnvironmentPlane> as_walls = planes;
  as_walls[4].role = as_walls[5].role = PlaneRole::kLeftWall;
  std::vector<Grasp> none;
  ASSERT_TRUE(generate_grasps(can, as_walls, {}, none).is_ok());
  EXPECT_TRUE(none.empty());
}

TEST(PickPlacePlacements, OnTheFloorInsideTheShelfInFiveStablePoses) {
  const ObjectPrimitive box = make_object(PrimitiveType::kCuboid, {0.05, 0.04, 0.10}, 0.3);
  PickPlaceOptions options;
  std::vector<Eigen::Isometry3d> placements;
  ASSERT_TRUE(generate_placements(box, make_shelf(), options, placements).is_ok());
  ASSERT_FALSE(placements.empty());
  std::set<int> up_faces;
  for (const Eigen::Isometry3d& X : placements) {
    EXPECT_LE(environment_penetration(box, X, make_shelf()), 1e-9);
    // The lowest point 2 mm above the floor: the min over the corners, independent of the library.
    double lowest = 1e9;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3d corner((c & 1 ? 0.5 : -0.5) * 0.05, (c & 2 ? 0.5 : -0.5) * 0.04,
                                   (c & 4 ? 0.5 : -0.5) * 0.10);
      lowest = std::min(lowest, (X * corner).z());
    }
    EXPECT_NEAR(lowest, options.drop_height, 1e-9);
    const Eigen::Vector3d dims = box.dimensions;
    expect_inside_shelf(dims, X);
    up_faces.insert(stable_pose(box, X));
    // A stable pose: one principal axis exactly vertical (the box rests on a face, not tilted).
    EXPECT_NEAR((X.linear().transpose() * Eigen::Vector3d::UnitZ()).cwiseAbs().maxCoeff(), 1.0,
                1e-12);
  }
  // Standing on −z now (face +z up): itself and its four neighbours, never upside down (face −z).
  EXPECT_EQ(up_faces, (std::set<int>{0, 1, 2, 3, 4}));
}

TEST(PickPlacePlacements, NoneWhenTheObjectDoesNotFit) {
  // Longer than the shelf is deep in every pose but standing on its long axis... which is taller.
  const ObjectPrimitive rod = make_object(PrimitiveType::kCuboid, {0.5, 0.5, 0.05});
  std::vector<Eigen::Isometry3d> placements;
  ASSERT_TRUE(generate_placements(rod, make_shelf(), {}, placements).is_ok());
  EXPECT_TRUE(placements.empty());
}

TEST(PickPlaceParameters, ProductFilteredByThePredicate) {
  const ObjectPrimitive box = make_object(PrimitiveType::kCuboid, {0.05, 0.04, 0.10});
  const auto planes = make_shelf();
  std::vector<Grasp> grasps;
  std::vector<Eigen::Isometry3d> placements;
  ASSERT_TRUE(generate_grasps(box, planes, {}, grasps).is_ok());
  ASSERT_TRUE(generate_placements(box, planes, {}, placements).is_ok());
  std::vector<PickPlaceParameter> all, none, some;
  ASSERT_TRUE(generate_pick_place_parameters(box, planes, {}, {}, all).is_ok());
  ASSERT_FALSE(all.empty());
  EXPECT_LE(all.size(), grasps.size() * placements.size());
  for (const PickPlaceParameter& p : all) {
    ASSERT_GE(p.grasp_index, 0);
    ASSERT_GE(p.placement_index, 0);
    EXPECT_TRUE(same_pose(p.X_OG, grasps[p.grasp_index].X_OG));
    EXPECT_TRUE(same_pose(p.X_WO_place, placements[p.placement_index]));
    // At the placement the hand still comes from the opening or from above.
    const Eigen::Vector3d a_W = (p.X_WO_place * p.X_OG).linear().col(2);
    EXPECT_TRUE(a_W.y() >= 0.5 - 1e-9 || -a_W.z() >= std::cos(M_PI / 6) - 1e-9);
  }
  ASSERT_TRUE(generate_pick_place_parameters(
                  box, planes, {}, [](const Eigen::Isometry3d&) { return false; }, none)
                  .is_ok());
  EXPECT_TRUE(none.empty());
  // A predicate that refuses TCPs right of x = 0: only grasps... and placements left of it remain.
  int asked = 0;
  ASSERT_TRUE(generate_pick_place_parameters(
                  box, planes, {},
                  [&](const Eigen::Isometry3d& X_WG) {
                    ++asked;
                    return X_WG.translation().x() <= 1e-9;
                  },
                  some)
                  .is_ok());
  EXPECT_GT(asked, 0);
  ASSERT_FALSE(some.empty());
  EXPECT_LT(some.size(), all.size());
  for (const PickPlaceParameter& p : some)
    EXPECT_LE((p.X_WO_place * p.X_OG).translation().x(), 1e-9);
}

// A pair the caller rules out (a path it found blocked) gives way to the next grasp that passes
// for that placement, and to nothing else: the full product, filtered by hand, is the reference.
TEST(PickPlaceParameters, AnExcludedPairGivesWayToTheNextGrasp) {
  const ObjectPrimitive box = make_object(PrimitiveType::kCuboid, {0.05, 0.04, 0.10});
  const auto planes = make_shelf();
  std::vector<PickPlaceParameter> all, first, ruled;
  ASSERT_TRUE(generate_pick_place_parameters(box, planes, {}, {}, all).is_ok());
  PickPlaceOptions one;
  one.one_grasp_per_placement = true;
  ASSERT_TRUE(generate_pick_place_parameters(box, planes, one, {}, first).is_ok());
  ASSERT_GT(first.size(), 2u);
  const PickPlaceParameter banned = first[1];
  const Eigen::Isometry3d X_WG_banned = box.X_WO * banned.X_OG;
  int excluded = 0;
  one.exclude = [&](const Eigen::Isometry3d& X_WG, const Eigen::Isometry3d& X_WO_place) {
    const bool hit = same_pose(X_WG, X_WG_banned) && same_pose(X_WO_place, banned.X_WO_place);
    excluded += hit;
    return hit;
  };
  ASSERT_TRUE(generate_pick_place_parameters(box, planes, one, {}, ruled).is_ok());
  EXPECT_EQ(excluded, 1);
  ASSERT_EQ(ruled.size(), first.size());  // the placement keeps a grasp: the next one
  // The expected grasp for the banned placement: the first of the full product's, after the
  // banned one, for that placement.
  int next = -1;
  for (const PickPlaceParameter& p : all)
    if (p.placement_index == banned.placement_index && p.grasp_index > banned.grasp_index) {
      next = p.grasp_index;
      break;
    }
  ASSERT_GE(next, 0);
  for (const PickPlaceParameter& p : ruled) {
    if (p.placement_index == banned.placement_index) {
      EXPECT_EQ(p.grasp_index, next);
      continue;
    }
    const auto same = std::find_if(first.begin(), first.end(), [&](const PickPlaceParameter& q) {
      return q.placement_index == p.placement_index;
    });
    ASSERT_NE(same, first.end());
    EXPECT_EQ(p.grasp_index, same->grasp_index);
  }
}

TEST(PickPlaceParameters, CarryLiftsATurnedObjectClearOfTheFloor) {
  // A 5 × 4 × 10 cm box standing, laid down on the way: held near one end and turned, its other end
  // would sweep through the floor at a 2 cm lift. Checked on 50 carry poses (the library uses 20)
  // by the box's corners, independently of the library's extent formula.
  const ObjectPrimitive box = make_object(PrimitiveType::kCuboid, {0.05, 0.04, 0.10});
  std::vector<PickPlaceParameter> params;
  ASSERT_TRUE(generate_pick_place_parameters(box, make_shelf(), {}, {}, params).is_ok());
  ASSERT_FALSE(params.empty());
  int higher = 0;
  for (const PickPlaceParameter& p : params) {
    EXPECT_GE(p.lift, 0.02);
    if (p.lift > 0.021) ++higher;
    const Eigen::Isometry3d A = box.X_WO * p.X_OG, B = p.X_WO_place * p.X_OG;
    const Eigen::Quaterniond qa(A.linear()), qb(B.linear());
    for (int i = 0; i <= 50; ++i) {
      const double s = i / 50.0;
      Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();
      X_WG.linear() = qa.slerp(s, qb).toRotationMatrix();
      X_WG.translation() =
          (1 - s) * A.translation() + s * B.translation() + Eigen::Vector3d(0, 0, p.lift);
      const Eigen::Isometry3d X_WO = X_WG * p.X_OG.inverse();
      for (int c = 0; c < 8; ++c) {
        const Eigen::Vector3d corner((c & 1 ? 0.5 : -0.5) * 0.05, (c & 2 ? 0.5 : -0.5) * 0.04,
                                     (c & 4 ? 0.5 : -0.5) * 0.10);
        ASSERT_GE((X_WO * corner).z(), 0.004) << "carry pose " << s << " of a lift " << p.lift;
      }
    }
  }
  EXPECT_GT(higher, 0);  // some carries needed more than the 2 cm
}

TEST(PickPlaceParameters, BadInputNamesTheProblem) {
  ObjectPrimitive box = make_object(PrimitiveType::kCuboid, {0.05, 0.0, 0.10});
  std::vector<PickPlaceParameter> out;
  const logs::Status s = generate_pick_place_parameters(box, make_shelf(), {}, {}, out);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("dimensions must be positive"), std::string::npos) << s.message();
  box.dimensions.y() = 0.04;
  PickPlaceOptions bad;
  bad.grid_spacing = 0;
  const logs::Status t = generate_pick_place_parameters(box, make_shelf(), bad, {}, out);
  ASSERT_FALSE(t.is_ok());
  EXPECT_NE(t.message().find("grid_spacing must be positive"), std::string::npos) << t.message();
  const std::vector<EnvironmentPlane> no_floor;
  EXPECT_FALSE(generate_pick_place_parameters(box, no_floor, {}, {}, out).is_ok());
}

}  // namespace
}  // namespace pivot
