// Pick-and-place in the contact engine: a box lifted and placed within tolerance, a grasp whose
// friction cannot carry the object's weight (the analytic Coulomb bound 2·μ·F_grip against m·g)
// slipping out of the fingers, the two-pad drive against its force limit, and the reachability
// predicate against the shelf.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "alloc_counter.hpp"
#include "pivot/pick_place.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/pick_place.hpp"
#include "pivot/sim/skill_robot.hpp"
#include "pivot/sim/task.hpp"

namespace pivot::sim {
namespace {

// The default shelf (back wall, no yaw), the Panda at its ready pose, one 5 × 5 × 10 cm box of
// `mass` standing in the middle of the floor, 8 cm in from the opening.
Scene box_scene(double mass) {
  Scene scene;
  scene.robot.urdf = "panda.urdf";
  scene.robot.q = {0.0, -M_PI / 4, 0.0, -3 * M_PI / 4, 0.0, M_PI / 2, M_PI / 4};
  scene.robot.X_WBase = Eigen::Isometry3d(Eigen::Translation3d(0.0, -0.25, 0.0));
  SceneObject box;
  box.name = "box";
  box.shape = ObjectShape::kCuboid;
  box.dimensions = Eigen::Vector3d(0.05, 0.05, 0.10);
  box.mass = mass;
  box.X_WO = scene.shelf.X_WS() * Eigen::Translation3d(0.0, 0.08, 0.05);
  scene.objects.push_back(box);
  return scene;
}

// A front grasp across O x at the box's centre and a placement 10 cm to the right, turned −45°
// (turned +45° there the 20 cm palm would hit the right wall).
PickPlaceParameter front_grasp(const Scene& scene) {
  PickPlaceParameter p;
  p.width = 0.05;
  // Approach +y_W (into the shelf) through the −y face, fingers closing along O x.
  p.X_OG.linear().col(0) = Eigen::Vector3d::UnitX().cross(Eigen::Vector3d::UnitY());
  p.X_OG.linear().col(1) = Eigen::Vector3d::UnitX();
  p.X_OG.linear().col(2) = Eigen::Vector3d::UnitY();
  p.X_OG.translation() = Eigen::Vector3d(0, -0.005, 0);
  p.X_WO_place = scene.shelf.X_WS() * Eigen::Translation3d(0.10, 0.08, 0.052) *
                 Eigen::AngleAxisd(-M_PI / 4, Eigen::Vector3d::UnitZ());
  return p;
}

TEST(PickPlaceSim, LiftsAndPlacesABoxWithinTolerance) {
  const Scene scene = box_scene(0.3);
  const ObjectPrimitive truth = true_primitive(scene.objects[0]);
  const PickPlaceParameter p = front_grasp(scene);
  ASSERT_TRUE(pick_place_reachability(scene, truth)(truth.X_WO * p.X_OG));
  PickPlaceResult r;
  ASSERT_TRUE(execute_pick_place(scene, truth, p, {}, r).is_ok());
  EXPECT_TRUE(r.success) << r.end << ": " << r.reason;
  EXPECT_EQ(r.end, "placed") << r.reason;
  EXPECT_LE(r.position_error, 0.015);
  EXPECT_LE(r.rotation_error, 10 * M_PI / 180);
  // It really moved: 10 cm to the right (and turned by 45°: rotation_error above).
  const Eigen::Vector3d moved = r.X_WO_end.translation() - truth.X_WO.translation();
  EXPECT_NEAR(moved.x(), 0.10, 0.015);
  EXPECT_NEAR(r.X_WO_end.translation().z(), truth.X_WO.translation().z(), 0.005);
  // Both fingers pressed with the grip force (the Franka's force-limited grasp).
  EXPECT_NEAR(r.min_grip_force, PickPlaceExecOptions{}.grip_force, 2.0);
  EXPECT_LT(r.max_slip, 0.005);
  EXPECT_GT(r.duration, 1.0);
}

// The observer sees every control step in the path's order, changes nothing, and what it sees is
// the physics: the pads press with the grip force while they hold, and the box stays where the
// hand holds it while it is carried.
TEST(PickPlaceSim, ObserverSeesEveryStepOfThePath) {
  const Scene scene = box_scene(0.3);
  const ObjectPrimitive truth = true_primitive(scene.objects[0]);
  const PickPlaceParameter p = front_grasp(scene);
  const PickPlaceExecOptions options;
  PickPlaceResult plain, watched;
  ASSERT_TRUE(execute_pick_place(scene, truth, p, options, plain).is_ok());
  std::vector<std::string> phases;
  std::vector<double> times;
  double min_hold_grip = 1e9, max_hold_grip = 0, max_carry_offset = 0;
  Eigen::Isometry3d X_GO_hold = Eigen::Isometry3d::Identity();
  std::size_t arm_joints = 0;
  const auto observer = [&](const PickPlaceStep& k) {
    if (phases.empty() || phases.back() != k.phase) phases.push_back(k.phase);
    times.push_back(k.time);
    ASSERT_NE(k.model, nullptr);
    ASSERT_NE(k.data, nullptr);
    EXPECT_EQ(k.data->time, k.time);
    ASSERT_NE(k.q_arm, nullptr);
    arm_joints = static_cast<std::size_t>(k.q_arm->size());
    if (std::string(k.phase) == "hold") {
      min_hold_grip = std::min({min_hold_grip, k.grip_left, k.grip_right});
      max_hold_grip = std::max({max_hold_grip, k.grip_left, k.grip_right});
      X_GO_hold = k.X_WG_actual.inverse() * k.X_WO;
    }
    if (std::string(k.phase) == "carry")
      max_carry_offset =
          std::max(max_carry_offset,
                   (k.X_WO.translation() - (k.X_WG_actual * X_GO_hold).translation()).norm());
  };
  ASSERT_TRUE(execute_pick_place(scene, truth, p, options, watched, observer).is_ok());
  // Watching changes nothing.
  EXPECT_EQ(watched.end, plain.end);
  EXPECT_EQ(watched.X_WO_end.matrix(), plain.X_WO_end.matrix());
  EXPECT_EQ(watched.duration, plain.duration);
  EXPECT_EQ(phases, (std::vector<std::string>{"pre-grasp", "approach", "close", "hold", "lift",
                                              "carry", "lower", "open", "retreat", "settle"}));
  // One step per control period, the last at the execution's end.
  ASSERT_GT(times.size(), 100u);
  for (std::size_t i = 1; i < times.size(); ++i)
    EXPECT_NEAR(times[i] - times[i - 1], options.physics.control_dt, 1e-9) << i;
  EXPECT_DOUBLE_EQ(times.back(), plain.duration);
  EXPECT_EQ(arm_joints, 7u);  // the Panda's arm joints
  // Held: each pad's normal force settles at the drive's force limit (the target is past the box).
  EXPECT_NEAR(max_hold_grip, options.grip_force, 0.1 * options.grip_force);
  EXPECT_GT(min_hold_grip, 0.0);
  // Carried: the box keeps its place in the hand within the slip threshold.
  EXPECT_LT(max_carry_offset, options.slip_distance);
}

// With friction μ between pads and object and grip F per finger, the fingers carry at most 2 μ F
// of weight (Coulomb): a box heavier than that slips out while it is lifted; a lighter one stays.
TEST(PickPlaceSim, SlipsWhenFrictionCannotCarryTheWeight) {
  PickPlaceExecOptions options;
  options.grip_force = 5.0;
  options.physics.friction.finger = 0.2;
  const double g = 9.81;
  // 2 μ F = 2 N; m g = 4.9 N for 0.5 kg (slips), 0.98 N for 0.1 kg (holds).
  const double bound = 2 * options.physics.friction.finger * options.grip_force;
  {
    const Scene heavy = box_scene(0.5);
    ASSERT_GT(heavy.objects[0].mass * g, 1.5 * bound);
    const ObjectPrimitive truth = true_primitive(heavy.objects[0]);
    PickPlaceResult r;
    ASSERT_TRUE(execute_pick_place(heavy, truth, front_grasp(heavy), options, r).is_ok());
    EXPECT_FALSE(r.success) << r.reason;
    EXPECT_TRUE(r.end == "slipped" || r.end == "dropped") << r.end << ": " << r.reason;
    EXPECT_GT(r.max_slip, options.slip_distance);
  }
  {
    const Scene light = box_scene(0.1);
    ASSERT_LT(light.objects[0].mass * g, bound / 1.5);
    const ObjectPrimitive truth = true_primitive(light.objects[0]);
    PickPlaceResult r;
    ASSERT_TRUE(execute_pick_place(light, truth, front_grasp(light), options, r).is_ok());
    EXPECT_TRUE(r.success) << r.end << ": " << r.reason;
    EXPECT_LT(r.max_slip, 0.005);
  }
}

TEST(PickPlaceSim, PadPressesWithItsForceLimit) {
  // One pad driven 2 cm into a fixed box along its y axis with a 7 N limit: the contact force is
  // the limit, not the stiffness times the error (60 N).
  PhysicsOptions po;
  po.gravity.setZero();
  PhysicsModel model(po);
  ASSERT_TRUE(model
                  .add_static_box("wall", Eigen::Isometry3d(Eigen::Translation3d(0, 0.05, 0)),
                                  Eigen::Vector3d(0.2, 0.02, 0.2), Material::kShelfWall)
                  .is_ok());
  PadSpec spec;
  ASSERT_TRUE(
      model.add_pad("pad", spec, Eigen::Isometry3d(Eigen::Translation3d(0, 0.036, 0))).is_ok());
  PhysicsData data(model);
  data.pads[0].X_WRef = Eigen::Isometry3d(Eigen::Translation3d(0, 0.056, 0));
  data.pads[0].force_limit[1] = 7.0;
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(step(model, data).is_ok());
  EXPECT_NEAR(data.pads[0].contact_wrench_W.y(), -7.0, 0.05);
  EXPECT_NEAR(data.X_WB[0].translation().y(), 0.036, 0.001);  // against the wall's face at 0.04
  // Wrong data for the model: refused with the reason.
  PhysicsData other = data;
  other.pads.clear();
  const Status s = step(model, other);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("pad drives"), std::string::npos) << s.message();
}

TEST(PickPlaceSim, PadsHoldingABoxAllocateNothingOnceWarm) {
  // Two pads squeezing a 0.2 kg box off the floor, in dynamic mode.
  PhysicsOptions po;
  po.inertia = true;
  PhysicsModel model(po);
  ASSERT_TRUE(model
                  .add_static_box("floor", Eigen::Isometry3d(Eigen::Translation3d(0, 0, -0.01)),
                                  Eigen::Vector3d(0.5, 0.5, 0.02), Material::kShelfBottom)
                  .is_ok());
  ASSERT_TRUE(model
                  .add_box("box", Eigen::Vector3d(0.04, 0.04, 0.08), 0.2,
                           Eigen::Isometry3d(Eigen::Translation3d(0, 0, 0.04)))
                  .is_ok());
  PadSpec spec;
  for (double s : {1.0, -1.0})
    ASSERT_TRUE(
        model.add_pad("pad", spec, Eigen::Isometry3d(Eigen::Translation3d(0, s * 0.025, 0.05)))
            .is_ok());
  PhysicsData d(model);
  // Close at 5 cm, then lift the references to 7 cm.
  for (double z : {0.05, 0.07}) {
    for (int side = 0; side < 2; ++side) {
      d.pads[side].X_WRef = Eigen::Isometry3d(Eigen::Translation3d(0, 0, z));
      d.pads[side].force_limit[1] = 10.0;
    }
    for (int i = 0; i < 100; ++i) ASSERT_TRUE(step(model, d).is_ok());
  }
  const long before = g_allocations.load();
  for (int i = 0; i < 100; ++i) ASSERT_TRUE(step(model, d).is_ok());
  EXPECT_EQ(g_allocations.load() - before, 0);
  // Held 2 cm up by friction alone (2 · 1.0 · 10 N against 1.96 N).
  EXPECT_NEAR(d.X_WO(model, 0).translation().z(), 0.06, 0.003);
}

TEST(PickPlaceSim, ReachabilityRefusesTheShelfAndTheUnreachable) {
  const Scene scene = box_scene(0.3);
  const ObjectPrimitive truth = true_primitive(scene.objects[0]);
  const auto reachable = pick_place_reachability(scene, truth);
  const PickPlaceParameter p = front_grasp(scene);
  EXPECT_TRUE(reachable(truth.X_WO * p.X_OG));
  // 2 m away: out of the arm's reach.
  EXPECT_FALSE(reachable(Eigen::Translation3d(0, 2.0, 0) * truth.X_WO * p.X_OG));
  // The TCP inside the back board: the hand hits the shelf.
  const Eigen::Isometry3d in_back = scene.shelf.X_WS() *
                                    Eigen::Translation3d(0, scene.shelf.depth + 0.005, 0.05) *
                                    Eigen::Isometry3d(p.X_OG.linear());
  EXPECT_FALSE(reachable(in_back));
  // A scene without a robot refuses everything.
  Scene no_robot = scene;
  no_robot.robot.urdf.clear();
  EXPECT_FALSE(pick_place_reachability(no_robot, truth)(truth.X_WO * p.X_OG));
}

TEST(PickPlaceSim, ReachabilityTriesOtherArmConfigurationsNearTheWalls) {
  // Task 3's goal, where the IK solution from the ready pose puts a link through a wall for half
  // of the hand's poses that a second solution clears (14 of 28 with one configuration, all 28
  // with four). The hand's poses: at the pick and at every placement the geometric filters keep.
  Task task;
  ASSERT_TRUE(sample_task(3, {}, task).is_ok());
  ObjectPrimitive can = true_primitive(task.scene.objects[0]);
  can.X_WO = task.X_WO_goal;
  std::vector<PickPlaceParameter> params;
  ASSERT_TRUE(
      generate_pick_place_parameters(can, shelf_planes(task.scene.shelf), {}, {}, params).is_ok());
  ASSERT_GE(params.size(), 20u);
  std::vector<Eigen::Isometry3d> poses;
  for (const PickPlaceParameter& p : params) {
    poses.push_back(can.X_WO * p.X_OG);
    poses.push_back(p.X_WO_place * p.X_OG);
  }
  const auto one = pick_place_reachability(task.scene, can, 1);
  const auto four = pick_place_reachability(task.scene, can, 4);
  std::vector<bool> by_four(poses.size());
  int n_one = 0, n_four = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const bool a = one(poses[i]);
    by_four[i] = four(poses[i]);
    n_one += a, n_four += by_four[i];
    // The first configuration tried is the same: what it reaches, more tries reach too.
    if (a) {
      EXPECT_TRUE(by_four[i]) << "grasp " << i;
    }
  }
  EXPECT_GT(n_four, n_one) << "no grasp needed a second arm configuration";
  // The answer for a pose does not depend on what was asked before: again, in reverse order.
  for (std::size_t i = poses.size(); i-- > 0;) EXPECT_EQ(four(poses[i]), by_four[i]) << i;
  // No configuration to try refuses everything.
  EXPECT_FALSE(pick_place_reachability(task.scene, can, 0)(poses[0]));
}

TEST(PickPlaceSim, GeneratedParametersExecuteOnASampledScene) {
  Scene scene;
  ASSERT_TRUE(sample_scene(3, {}, scene).is_ok());
  const ObjectPrimitive truth = true_primitive(scene.objects[0]);
  const std::vector<EnvironmentPlane> planes = shelf_planes(scene.shelf);
  std::vector<PickPlaceParameter> params;
  ASSERT_TRUE(generate_pick_place_parameters(truth, planes, {},
                                             pick_place_reachability(scene, truth), params)
                  .is_ok());
  // Scene 3: a 4.8 cm tomato soup can standing in the open (docs/pick_place.md's table).
  ASSERT_FALSE(params.empty());
  for (std::size_t i = 0; i < params.size() && i < 3; ++i) {
    PickPlaceResult r;
    ASSERT_TRUE(execute_pick_place(scene, truth, params[i], {}, r).is_ok());
    EXPECT_FALSE(r.end.empty());
    EXPECT_FALSE(r.reason.empty());
  }
  // Bad input is an error, not a result.
  PickPlaceResult r;
  PickPlaceParameter bad;
  bad.width = 0;
  const Status s = execute_pick_place(scene, truth, bad, {}, r);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("width must be positive"), std::string::npos) << s.message();
  Scene no_robot = scene;
  no_robot.robot.urdf.clear();
  const Status t = execute_pick_place(no_robot, truth, params[0], {}, r);
  ASSERT_FALSE(t.is_ok());
  EXPECT_NE(t.message().find("no robot"), std::string::npos) << t.message();
}

}  // namespace
}  // namespace pivot::sim
