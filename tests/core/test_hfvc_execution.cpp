// The execution's pose comparison (compare_object_poses): errors and ADD agree on symmetric
// poses, against hand-derived values.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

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

// The planar delta reads a turn over the primitive's symmetries: a box turned π + 0.1 about z has
// turned 0.1 (and one turned by an x half turn as well, 0.1); a standing can spun 1 rad has not
// turned; a lying can turned π − 0.2 has turned −0.2. The shift is the centres' difference.
TEST(PlanarDelta, TurnsAreReadOverTheSymmetries) {
  const Eigen::Matrix3d R0 = AngleAxisd(0.3, Vector3d::UnitZ()).matrix();
  const Isometry3d A = pose(Vector3d(0.1, 0.2, 0.05), R0);
  const auto delta = [&](const pivot::ObjectPrimitive& o, const Eigen::Matrix3d& R,
                         const Vector3d& shift) {
    return pivot::planar_delta_over_symmetries(o, A, pose(A.translation() + shift, R));
  };
  std::array<double, 3> d =
      delta(box(), AngleAxisd(M_PI + 0.1, Vector3d::UnitZ()).matrix() * R0, {0.01, -0.02, 0});
  EXPECT_NEAR(d[0], 0.01, 1e-12);
  EXPECT_NEAR(d[1], -0.02, 1e-12);
  EXPECT_NEAR(d[2], 0.1, 1e-9);
  d = delta(box(),
            AngleAxisd(-0.1, Vector3d::UnitZ()).matrix() * R0 *
                AngleAxisd(M_PI, Vector3d::UnitX()).matrix(),
            Vector3d::Zero());
  EXPECT_NEAR(d[2], -0.1, 1e-9);
  EXPECT_NEAR(delta(box(), AngleAxisd(0.2, Vector3d::UnitZ()).matrix() * R0, Vector3d::Zero())[2],
              0.2, 1e-9);  // no symmetry is nearer than the turn itself
  EXPECT_NEAR(
      delta(cylinder(), AngleAxisd(1.0, Vector3d::UnitZ()).matrix() * R0, Vector3d::Zero())[2],
      0.0, 1e-12);
  const Eigen::Matrix3d lying = R0 * AngleAxisd(M_PI / 2, Vector3d::UnitX()).matrix();
  const Isometry3d L = pose(A.translation(), lying);
  d = pivot::planar_delta_over_symmetries(
      cylinder(), L, pose(A.translation(), AngleAxisd(M_PI - 0.2, Vector3d::UnitZ()) * lying));
  EXPECT_NEAR(d[2], -0.2, 1e-9);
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

// pull_obstruction against hand-worked cases: a box 0.1 × 0.1 × 0.2 m standing with its centre at
// (0, 0, 0.1), the opening along −y.
namespace {

pivot::ObjectPrimitive standing_box() {
  pivot::ObjectPrimitive o;
  o.type = pivot::PrimitiveType::kCuboid;
  o.dimensions = Vector3d(0.1, 0.1, 0.2);
  o.X_WO = pose(Vector3d(0, 0, 0.1), Eigen::Matrix3d::Identity());
  return o;
}

pivot::HfvcParameter parameter(const Isometry3d& X_WG, const Vector3d& p_OC, const Vector3d& n_O) {
  pivot::HfvcParameter p;
  p.subgoal.X_WO = X_WG;
  p.contact.p_OC = p_OC;
  p.contact.n_O = n_O;
  return p;
}

// The floor z = 0 under the standing box, 0.5 × 0.5 m.
pivot::EnvironmentPlane floor_plane() {
  pivot::EnvironmentPlane floor;
  floor.role = pivot::PlaneRole::kFloor;
  floor.half_size = Eigen::Vector2d(0.25, 0.25);
  return floor;
}

// A back wall 1 cm behind the standing box (its back face at y = 0.05).
pivot::EnvironmentPlane back_wall() {
  pivot::EnvironmentPlane wall;
  wall.role = pivot::PlaneRole::kBackWall;
  wall.normal_W = Vector3d(0, -1, 0);
  wall.offset = -0.06;
  wall.centre_W = Vector3d(0, 0.06, 0.15);
  wall.axis_u_W = Vector3d::UnitX();
  wall.axis_v_W = Vector3d::UnitZ();
  wall.half_size = Eigen::Vector2d(0.25, 0.15);
  return wall;
}

}  // namespace

TEST(PullObstruction, TranslationsArePushesOnlyFromBehindOrAcross) {
  const pivot::ObjectPrimitive o = standing_box();
  const pivot::ExecutionOptions options;  // μ = 1, margin 0: pulls are motions within 45°
  const Isometry3d into = pose(Vector3d(0, 0.1, 0.1), Eigen::Matrix3d::Identity());
  const Isometry3d out = pose(Vector3d(0, -0.1, 0.1), Eigen::Matrix3d::Identity());
  const Isometry3d left = pose(Vector3d(-0.1, 0, 0.1), Eigen::Matrix3d::Identity());
  const Vector3d front(0, -0.05, 0), n_front(0, -1, 0);
  EXPECT_EQ(pivot::pull_obstruction(o, parameter(into, front, n_front), options), "");
  EXPECT_EQ(pivot::pull_obstruction(o, parameter(left, front, n_front), options), "");
  const std::string pull = pivot::pull_obstruction(o, parameter(out, front, n_front), options);
  EXPECT_NE(pull.find("pull"), std::string::npos) << pull;
  EXPECT_NE(pull.find("0°"), std::string::npos) << pull;
  // A contact normal 30° off the motion (a corner's face): a pull at μ = 1 (needs > 45°), allowed
  // with a fingertip of friction tan 70° (needs > 20°).
  const Vector3d n30(-std::sin(M_PI / 6), -std::cos(M_PI / 6), 0);
  EXPECT_NE(pivot::pull_obstruction(o, parameter(out, front, n30), options), "");
  pivot::ExecutionOptions grippy = options;
  grippy.hand_friction = std::tan(70 * M_PI / 180);
  EXPECT_EQ(pivot::pull_obstruction(o, parameter(out, front, n30), grippy), "");
  pivot::ExecutionOptions off = options;
  off.pull_margin = -1;
  EXPECT_EQ(pivot::pull_obstruction(o, parameter(out, front, n_front), off), "");
}

TEST(PullObstruction, ToppleAboutTheBackEdgeMovesEachContactAlongItsArc) {
  // Tipped back (+y) about the back bottom edge, the line y = 0.05, z = 0: the top goes to +y.
  const pivot::ObjectPrimitive o = standing_box();
  const Vector3d edge(0, 0.05, 0);
  const Eigen::Matrix3d R = AngleAxisd(-M_PI / 2, Vector3d::UnitX()).toRotationMatrix();
  const Isometry3d X_WG = pose(edge + R * (o.X_WO.translation() - edge), R);
  const pivot::ExecutionOptions options;
  // The front face at height 0.08 moves back and up: v ∝ (−x) × (p − edge) = (0, 0.08, 0.1),
  // 129° from its normal −y: a push.
  EXPECT_EQ(pivot::pull_obstruction(o, parameter(X_WG, Vector3d(0, -0.05, 0.08), {0, -1, 0}),
                                    options),
            "");
  // The back face moves straight along its own normal +y: a pull, 0° from it.
  const std::string back =
      pivot::pull_obstruction(o, parameter(X_WG, Vector3d(0, 0.05, 0.05), {0, 1, 0}), options);
  EXPECT_NE(back.find(" 0°"), std::string::npos) << back;
  // The top face's front edge: v ∝ (0, 0.2, 0.1), atan(0.2 / 0.1) = 63.4° from +z: a push.
  EXPECT_EQ(
      pivot::pull_obstruction(o, parameter(X_WG, Vector3d(0, -0.05, 0.1), {0, 0, 1}), options), "");
  // The top face right above the edge: v = (0, 0.2, 0) ⟂ +z: a drag by friction, allowed.
  EXPECT_EQ(
      pivot::pull_obstruction(o, parameter(X_WG, Vector3d(0, 0.05, 0.1), {0, 0, 1}), options), "");
  // With a fingertip of friction 0.2 (needs > 78.7°) the top's front edge is a pull; with a 20°
  // margin (needs > 58.7°) it is not.
  pivot::ExecutionOptions slippery = options;
  slippery.hand_friction = 0.2;
  const std::string top =
      pivot::pull_obstruction(o, parameter(X_WG, Vector3d(0, -0.05, 0.1), {0, 0, 1}), slippery);
  EXPECT_NE(top.find("63°"), std::string::npos) << top;
  slippery.pull_margin = 20 * M_PI / 180;
  EXPECT_EQ(
      pivot::pull_obstruction(o, parameter(X_WG, Vector3d(0, -0.05, 0.1), {0, 0, 1}), slippery), "");
}

// topple_obstruction against the analytic threshold. The standing box tipped back about its back
// bottom edge (depth D = 0.1), pushed on its front face at height h with the fingertip's friction
// lifting it (f ∝ (0, 1, k), k ≤ μ_h): it tips when N(h + kD) ≥ mg·D/2 while the edge holds,
// N ≤ μ_f(mg − kN), i.e. when D/2 ≤ μ_f·h + μ_f·k·D/2. At μ_h = 1, μ_f = 0.5: h ≥ 0.05 m.
TEST(ToppleObstruction, AFreeBoxTipsOnlyWhenPushedHighEnough) {
  const pivot::ObjectPrimitive o = standing_box();
  const Vector3d edge(0, 0.05, 0);
  const Eigen::Matrix3d R = AngleAxisd(-M_PI / 2, Vector3d::UnitX()).toRotationMatrix();
  pivot::HfvcParameter p = parameter(pose(edge + R * (o.X_WO.translation() - edge), R), Vector3d::Zero(),
                                     Vector3d(0, -1, 0));
  p.motion = pivot::MotionType::kTopple;
  std::vector<pivot::EnvironmentPlane> planes{floor_plane()};
  pivot::ExecutionOptions exact;
  exact.topple_friction_slack = 1.0;
  const auto at = [&](double h) {
    p.contact.p_OC = Vector3d(0, -0.05, h - 0.1);
    return pivot::topple_obstruction(o, planes, p, 0.0, exact);
  };
  EXPECT_EQ(at(0.06), "");
  EXPECT_EQ(at(0.15), "");
  EXPECT_NE(at(0.04).find("cannot start"), std::string::npos);
  EXPECT_NE(at(0.02), "");
  // A patch of half side 1.5 cm presses up to 1.5 cm higher: 4 cm tips, 3 cm does not.
  p.contact.p_OC = Vector3d(0, -0.05, 0.04 - 0.1);
  EXPECT_EQ(pivot::topple_obstruction(o, planes, p, 0.015, exact), "");
  p.contact.p_OC = Vector3d(0, -0.05, 0.03 - 0.1);
  EXPECT_NE(pivot::topple_obstruction(o, planes, p, 0.015, exact), "");
  // A floor of friction 1 holds the edge at any height (D/2 ≤ h + D/2): 3 cm tips.
  pivot::ExecutionOptions grippy = exact;
  grippy.modes.floor_friction = 1.0;
  EXPECT_EQ(pivot::topple_obstruction(o, planes, p, 0.0, grippy), "");
  // A back wall 1 cm behind the box runs along the edge: it cannot hold it (the box tips into
  // it), so 3 cm is still judged and does not tip.
  planes.push_back(back_wall());
  EXPECT_NE(pivot::topple_obstruction(o, planes, p, 0.0, exact), "");
  // A side wall 1 cm beside it, across the edge, which the box slides along as it tips: not
  // judged; 3 cm away it is again.
  pivot::EnvironmentPlane side = back_wall();
  side.role = pivot::PlaneRole::kLeftWall;
  side.normal_W = Vector3d::UnitX();
  side.axis_u_W = Vector3d::UnitY();
  side.centre_W = Vector3d(-0.06, 0, 0.15);
  planes.back() = side;
  EXPECT_EQ(pivot::topple_obstruction(o, planes, p, 0.0, exact), "");
  planes.back().offset = planes.back().centre_W.x() - 0.02;
  planes.back().centre_W.x() -= 0.02;
  EXPECT_NE(pivot::topple_obstruction(o, planes, p, 0.0, exact), "");
  // Without the wall 3 cm does not tip; as a pivot it is not this check's to judge.
  planes.pop_back();
  EXPECT_NE(pivot::topple_obstruction(o, planes, p, 0.0, exact), "");
  p.motion = pivot::MotionType::kPivot;
  EXPECT_EQ(pivot::topple_obstruction(o, planes, p, 0.0, exact), "");
}

// A cylinder tips about its rim, and its subgoal's frame is fixed only up to a turn about its own
// axis: the check must judge the same topple alike whatever that turn. A can 6 cm across and 10 cm
// tall standing on the floor, tipped a quarter turn about the rim point at +x: pushed on its side
// 1 cm below the top it tips (a third of its weight, pushed 9 cm up, tips it about the rim 3 cm
// from the centre, and the floor's friction holds the rim up to half its weight); pushed 1 cm
// above the floor by a frictionless fingertip it does not (the patch's arm is at most 2 cm against
// gravity's 3 cm, and the floor's friction bounds the push). A squat can, 8.6 cm across and 3.3 cm
// tall, pressed on the centre of its top does not tip either: the fingertip's drag tips it only
// through the top's height while its press rights it over the radius. A side wall touching the
// can, across the axis, does not change that: it does not hold a can's rim as it holds a box's
// edge.
TEST(ToppleObstruction, ACanTipsAboutItsRimWhateverItsSubgoalsTurnAboutItsAxis) {
  std::vector<pivot::EnvironmentPlane> planes{floor_plane()};
  pivot::ExecutionOptions options;
  pivot::ExecutionOptions slick = options;
  slick.hand_friction = 0.0;
  const auto tipped = [](const pivot::ObjectPrimitive& can, double beta) {
    const double r = 0.5 * can.dimensions.x();
    const Vector3d rim(r, 0, 0);
    const Eigen::Matrix3d R = AngleAxisd(M_PI / 2, Vector3d::UnitY()).toRotationMatrix();
    return pose(rim + R * (can.X_WO.translation() - rim),
                R * AngleAxisd(beta, Vector3d::UnitZ()).toRotationMatrix());
  };
  pivot::ObjectPrimitive tall;
  tall.type = pivot::PrimitiveType::kCylinder;
  tall.dimensions = Vector3d(0.06, 0.06, 0.1);
  tall.X_WO = pose(Vector3d(0, 0, 0.05), Eigen::Matrix3d::Identity());
  pivot::ObjectPrimitive squat = tall;
  squat.dimensions = Vector3d(0.086, 0.086, 0.033);
  squat.X_WO.translation().z() = 0.0165;
  const double patch = 0.01;
  for (double beta : {0.0, 0.6, 1.5, 2.5}) {
    const auto verdict = [&](const pivot::ObjectPrimitive& can, const Vector3d& p_OC,
                             const Vector3d& n_O, const pivot::ExecutionOptions& o) {
      pivot::HfvcParameter p = parameter(tipped(can, beta), p_OC, n_O);
      p.motion = pivot::MotionType::kTopple;
      return pivot::topple_obstruction(can, planes, p, patch, o);
    };
    EXPECT_EQ(verdict(tall, Vector3d(-0.03, 0, 0.04), Vector3d(-1, 0, 0), options), "") << beta;
    EXPECT_EQ(verdict(tall, Vector3d(-0.03, 0, 0.04), Vector3d(-1, 0, 0), slick), "") << beta;
    EXPECT_NE(verdict(tall, Vector3d(-0.03, 0, -0.04), Vector3d(-1, 0, 0), slick), "") << beta;
    EXPECT_NE(verdict(squat, Vector3d(0, 0, 0.0165), Vector3d(0, 0, 1), options), "") << beta;
    // A side wall at y = −0.043 touching the squat can, its normal along the tipping axis.
    planes.push_back(back_wall());
    planes.back().role = pivot::PlaneRole::kLeftWall;
    planes.back().normal_W = Vector3d::UnitY();
    planes.back().offset = -0.043;
    planes.back().centre_W = Vector3d(0, -0.043, 0.15);
    EXPECT_NE(verdict(squat, Vector3d(0, 0, 0.0165), Vector3d(0, 0, 1), options), "") << beta;
    planes.pop_back();
  }
}

// The fingertip at the subgoal: the standing box tipped back about its back bottom edge, dragged
// by its top face. Away from walls the top's back edge ends level with the floor, which the
// fingertip's thickness clears (the patch's side is not counted: it slides on the face as the box
// turns). With the back wall 1 cm behind, the subgoal is moved flush against it and the top face
// ends pressed on the wall: the fingertip's centre would be a radius inside it.
TEST(ApproachObstruction, TheFingertipMustFitWhereTheContactEnds) {
  const pivot::ObjectPrimitive o = standing_box();
  const Vector3d edge(0, 0.05, 0);
  const Eigen::Matrix3d R = AngleAxisd(-M_PI / 2, Vector3d::UnitX()).toRotationMatrix();
  const Isometry3d tipped = pose(edge + R * (o.X_WO.translation() - edge), R);  // y in [0.05, 0.25]
  const Vector3d top_back(0, 0.05, 0.1), up(0, 0, 1);
  const double r = 0.01, patch = 0.01;
  pivot::ExecutionOptions options;
  options.topple_friction_slack = 0;  // only the room is judged here
  options.pull_margin = -1;
  options.slide_friction_slack = 0;
  pivot::HfvcParameter p = parameter(tipped, top_back, up);
  p.motion = pivot::MotionType::kTopple;
  std::vector<pivot::EnvironmentPlane> planes{floor_plane()};
  planes[0].half_size = Eigen::Vector2d(0.5, 0.5);
  EXPECT_EQ(pivot::approach_obstruction(o, planes, p, r, patch, options), "");
  // Flush against the wall (its face at y = 0.06): the box at y in [−0.14, 0.06]; dragged 2 cm in
  // front of the top's back edge (so that the approach clears the wall), which ends 2 cm up the
  // back face, pressed on the wall.
  planes.push_back(back_wall());
  p.contact.p_OC = Vector3d(0, 0.03, 0.1);
  p.subgoal.X_WO.translation().y() -= 0.19;
  p.subgoal.against_wall = true;
  const std::string trapped = pivot::approach_obstruction(o, planes, p, r, patch, options);
  EXPECT_NE(trapped.find("at the subgoal"), std::string::npos) << trapped;
  EXPECT_NE(trapped.find("-10 mm from the back wall"), std::string::npos) << trapped;
  // Not checked when asked not to.
  options.end_clearance = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(pivot::approach_obstruction(o, planes, p, r, patch, options), "");
}

// translation_obstruction against hand-worked cases, the standing box on a floor of friction 0.5
// and the fingertip's 1 (no slack): pushed from behind it slides; pressed on its front face and
// dragged sideways it would be pushed back just as hard as it is dragged (the normal force N
// against the drag μ_h·N ≥ μ_f·mg, with nothing across to hold the N), unless a back wall takes
// the N; dragged by its top it slides (μ_h·N ≥ μ_f(mg + N) for N ≥ mg); a lying cylinder rolls.
TEST(TranslationObstruction, ASlideNeedsSomethingToHoldThePressAcrossIt) {
  const pivot::ObjectPrimitive o = standing_box();
  std::vector<pivot::EnvironmentPlane> planes{floor_plane()};
  pivot::ExecutionOptions exact;
  exact.slide_friction_slack = 1.0;
  const Isometry3d into = pose(Vector3d(0, 0.1, 0.1), Eigen::Matrix3d::Identity());
  const Isometry3d left = pose(Vector3d(-0.1, 0, 0.1), Eigen::Matrix3d::Identity());
  const Vector3d front(0, -0.05, 0), n_front(0, -1, 0), top(0, 0, 0.1), n_top(0, 0, 1);
  EXPECT_EQ(pivot::translation_obstruction(o, planes, parameter(into, front, n_front), exact), "");
  EXPECT_EQ(pivot::translation_obstruction(o, planes, parameter(left, top, n_top), exact), "");
  const std::string slide =
      pivot::translation_obstruction(o, planes, parameter(left, front, n_front), exact);
  EXPECT_NE(slide.find("cannot start"), std::string::npos) << slide;
  // Pushed 40° off its normal it slides along t̂ only if the fingertip's friction cancels the
  // sideways part: tan 40° = 0.84 ≤ μ_h = 1 holds, at μ_h = 0.8 it does not.
  const Vector3d n40(std::sin(40 * M_PI / 180), -std::cos(40 * M_PI / 180), 0);
  EXPECT_EQ(pivot::translation_obstruction(o, planes, parameter(into, front, n40), exact), "");
  pivot::ExecutionOptions slippery = exact;
  slippery.hand_friction = 0.8;
  EXPECT_NE(pivot::translation_obstruction(o, planes, parameter(into, front, n40), slippery), "");
  // A back wall 1 cm behind: the front press goes into the wall, the drag μ_h·N ≥ μ_f·mg + μ_w·N.
  planes.push_back(back_wall());
  EXPECT_EQ(pivot::translation_obstruction(o, planes, parameter(left, front, n_front), exact), "");
  // … but not against a wall grippier than the fingertip: per unit N the best drag, part along
  // the slide and part lifting (which unloads the floor), is max over |v| ≤ 1 of
  // v_t + μ_f·v_z = √(1 + 0.25) = 1.118, less μ_w for the wall's friction.
  pivot::ExecutionOptions sticky_wall = exact;
  sticky_wall.modes.wall_friction = 1.2;
  pivot::ExecutionOptions less_sticky_wall = exact;
  less_sticky_wall.modes.wall_friction = 1.05;
  EXPECT_EQ(pivot::translation_obstruction(o, planes, parameter(left, front, n_front),
                                           less_sticky_wall),
            "");
  EXPECT_NE(
      pivot::translation_obstruction(o, planes, parameter(left, front, n_front), sticky_wall), "");
  // A lying cylinder pushed along the floor across its axis rolls: not judged.
  planes.pop_back();
  pivot::ObjectPrimitive can;
  can.type = pivot::PrimitiveType::kCylinder;
  can.dimensions = Vector3d(0.07, 0.07, 0.1);
  can.X_WO = pose(Vector3d(0, 0, 0.035), AngleAxisd(M_PI / 2, Vector3d::UnitY()).toRotationMatrix());
  const Isometry3d can_left =
      pose(Vector3d(-0.1, 0, 0.035), AngleAxisd(M_PI / 2, Vector3d::UnitY()).toRotationMatrix());
  EXPECT_EQ(pivot::translation_obstruction(can, planes,
                                           parameter(can_left, Vector3d(0.035, 0, 0),
                                                     Vector3d(1, 0, 0)),
                                           exact),
            "");
}

// start_balance_obstruction against the statics of a box dragged along the floor by a fingertip
// pressing on its top (N down, friction F forward). Sliding, the floor's friction is μ_f(mg + N)
// at floor level, so about the leading bottom edge F·H = μ_f(mg + N)·H tips the box and
// mg·D/2 + N·(D/2 + a) at most rights it (D the depth along the motion, a the patch's half side:
// its centre of pressure may sit up to a behind the contact). So the box stays flat for any press
// when μ_f·H ≤ D/2, for a hard enough one when μ_f·H < D/2 + a, and for none beyond. With
// D = 0.06, a = 0.01, μ_f = 0.5: H ≤ 0.06 m balances, H < 0.08 m balances pressing harder, and
// taller boxes leave a residual that grows with H.
TEST(StartBalanceObstruction, ATallBoxDraggedByItsTopTipsAFlatOneSlides) {
  const double mu_f = pivot::ExecutionOptions{}.modes.floor_friction, a = 0.01, mass = 0.3;
  ASSERT_DOUBLE_EQ(mu_f, 0.5);
  std::vector<pivot::EnvironmentPlane> planes{floor_plane()};
  pivot::HfvcSynthesizer synthesizer;
  const pivot::ExecutionOptions options;
  pivot::ExecutionOptions measure = options;
  measure.max_start_residual = 1e9;  // checked, never rejected: the residual alone
  const auto drag = [&](double H, const pivot::ExecutionOptions& o, double& residual) {
    pivot::ObjectPrimitive box;
    box.type = pivot::PrimitiveType::kCuboid;
    box.dimensions = Vector3d(0.06, 0.08, H);
    box.X_WO = pose(Vector3d(0, 0, H / 2), Eigen::Matrix3d::Identity());
    const Isometry3d goal = pose(Vector3d(0.05, 0, H / 2), Eigen::Matrix3d::Identity());
    return pivot::start_balance_obstruction(
        box, mass, planes, parameter(goal, Vector3d(0, 0, H / 2), Vector3d(0, 0, 1)), a, o,
        synthesizer, &residual);
  };
  double last = 0;
  for (double H : {0.03, 0.06, 0.07, 0.09, 0.12, 0.2}) {
    double residual = -1;
    EXPECT_EQ(drag(H, measure, residual), "") << H;
    if (H < (0.03 + a) / mu_f) {
      EXPECT_LT(residual, 1e-3) << "H " << H;
    } else {
      EXPECT_GT(residual, 0.1) << "H " << H;
      EXPECT_GT(residual, last) << "H " << H;
    }
    last = residual;
  }
  double residual = 0;
  const std::string tips = drag(0.2, options, residual);
  EXPECT_NE(tips.find("unbalanced"), std::string::npos) << tips;
  EXPECT_GT(residual, options.max_start_residual);
  EXPECT_EQ(drag(0.06, options, residual), "");
  // The tall box lying on its side, its long axis along the motion: D = 0.2, H = 0.06,
  // μ_f·H = 0.03 ≤ D/2 = 0.1. Its top face is its −x face (O's x axis points down).
  pivot::ObjectPrimitive flat;
  flat.type = pivot::PrimitiveType::kCuboid;
  flat.dimensions = Vector3d(0.06, 0.08, 0.2);
  const Eigen::Matrix3d R = AngleAxisd(M_PI / 2, Vector3d::UnitY()).toRotationMatrix();
  flat.X_WO = pose(Vector3d(0, 0, 0.03), R);
  const Isometry3d flat_goal = pose(Vector3d(0.05, 0, 0.03), R);
  EXPECT_EQ(pivot::start_balance_obstruction(
                flat, mass, planes, parameter(flat_goal, Vector3d(-0.03, 0, 0), {-1, 0, 0}), a,
                options, synthesizer, &residual),
            "");
  EXPECT_LT(residual, 1e-3);
  // Not checked when the option is off: no reason and no residual.
  pivot::ExecutionOptions off = options;
  off.max_start_residual = std::numeric_limits<double>::infinity();
  EXPECT_EQ(drag(0.2, off, residual), "");
  EXPECT_TRUE(std::isnan(residual));
}
