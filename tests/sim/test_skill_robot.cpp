// HFVC skills executed in the contact engine: hand-checked pushes, slides along a wall, pivots
// against a wall and topples, each from a few starting poses; infeasible parameters fail with a
// reason; the loop is bounded; the same seed gives the same execution.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

#include "pivot/HfvcStep.pb.h"
#include "pivot/SkillResult.pb.h"
#include "pivot/hfvc_execution.hpp"
#include "pivot/logs/mcap_reader.hpp"
#include "pivot/logs/recorder.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/estimated_scorer.hpp"
#include "pivot/sim/skill_log.hpp"
#include "pivot/sim/skill_robot.hpp"

namespace pivot::sim {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

// An axis-aligned shelf (S = W shifted) and one box or can at (x, y) on its floor, in the shelf
// frame; yaw about z.
Scene shelf_with(ObjectShape shape, const Vector3d& dimensions, double mass, double x, double y,
                 double yaw = 0.0, bool lying_on_side = false, bool arm = false) {
  Scene scene;
  scene.shelf.nominal_position = Vector3d(0, 0.3, 0.1);
  SceneObject o;
  o.name = "object";
  o.shape = shape;
  o.dimensions = dimensions;
  o.mass = mass;
  Isometry3d X_SO = Isometry3d::Identity();
  X_SO.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
  double half_height = dimensions.z() / 2;
  if (lying_on_side) {
    X_SO.linear() =
        X_SO.linear() * Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitX()).toRotationMatrix();
    half_height = dimensions.x() / 2;
  }
  X_SO.translation() = Vector3d(x, y, half_height);
  o.X_WO = scene.shelf.X_WS() * X_SO;
  scene.objects.push_back(o);
  if (arm) {
    scene.robot.urdf = "panda.urdf";
    scene.robot.q = {0.0, -M_PI / 4, 0.0, -3 * M_PI / 4, 0.0, M_PI / 2, M_PI / 4};
    scene.robot.X_WBase = Isometry3d(Eigen::Translation3d(0.0, -0.25, 0.0));
  }
  return scene;
}

struct SkillRun {
  ExecutionResult result;
  std::vector<HfvcParameter> parameters;
  HfvcParameter parameter;
};

// Executes the parameter with subgoal `slot` and the contact nearest `p_O_hint` on `face`.
// `watch`, if set, sees every step.
SkillRun run(const Scene& scene, int slot, int face, const Vector3d& p_O_hint,
             const SimSkillRobotOptions& robot_options = {}, const ExecutionOptions& options = {},
             const ExecutionObserver& watch = {}) {
  SkillRun out;
  const ObjectPrimitive object = true_primitive(scene.objects[0]);
  const std::vector<EnvironmentPlane> planes = shelf_planes(scene.shelf);
  EXPECT_TRUE(generate_parameters(object, planes, ParameterOptions{}, out.parameters).is_ok());
  int best = -1;
  for (std::size_t i = 0; i < out.parameters.size(); ++i) {
    const HfvcParameter& p = out.parameters[i];
    if (p.subgoal.slot != slot || p.contact.face != face) continue;
    if (best < 0 ||
        (p.contact.p_OC - p_O_hint).norm() < (out.parameters[best].contact.p_OC - p_O_hint).norm())
      best = static_cast<int>(i);
  }
  if (best < 0) {
    std::string have;
    for (const HfvcParameter& p : out.parameters)
      have += " " + std::to_string(p.subgoal.slot) + "/" + std::to_string(p.contact.face);
    ADD_FAILURE() << "no parameter with subgoal slot " << slot << " and face " << face
                  << " (slot/face:" << have << ")";
    return out;
  }
  out.parameter = out.parameters[best];
  std::unique_ptr<SimSkillRobot> robot;
  EXPECT_TRUE(SimSkillRobot::create(scene, robot_options, robot).is_ok());
  ExecutionTask task;
  task.object = object;
  task.planes = planes;
  task.parameter = out.parameter;
  task.mass = scene.objects[0].mass;
  HfvcSynthesizer synthesizer;
  ExecutionObserver observer = watch;
  if (std::getenv("PIVOT_SKILL_DEBUG")) {
    observer = [watch](const ExecutionStep& s) {
      if (watch) watch(s);
      const HandObservation& o = *s.observation;
      std::printf("t %.2f %s p_O (%.4f %.4f %.4f) hand (%.4f %.4f %.4f) |f| %.2f", o.time,
                  s.approach ? "approach" : "hfvc", o.X_WO.translation().x(),
                  o.X_WO.translation().y(), o.X_WO.translation().z(), o.p_WH.x(), o.p_WH.y(),
                  o.p_WH.z(), o.wrench_W.head<3>().norm());
      if (s.report) {
        const HfvcStepReport& r = *s.report;
        std::printf(" Vd (%.3f %.3f %.3f | %.3f %.3f %.3f) VO (%.3f %.3f %.3f | %.3f %.3f %.3f)",
                    r.V_WO_desired(0), r.V_WO_desired(1), r.V_WO_desired(2), r.V_WO_desired(3),
                    r.V_WO_desired(4), r.V_WO_desired(5), r.V_WO(0), r.V_WO(1), r.V_WO(2),
                    r.V_WO(3), r.V_WO(4), r.V_WO(5));
        std::printf(" e %.4f %.4f V_WH (%.4f %.4f %.4f | %.3f %.3f %.3f) nf %d f %.2f %s",
                    r.position_error, r.rotation_error, r.V_WH(0), r.V_WH(1), r.V_WH(2), r.V_WH(3),
                    r.V_WH(4), r.V_WH(5), r.n_force, r.force_magnitude,
                    s.synthesis->message().c_str());
      }
      std::printf("\n");
    };
  }
  const logs::Status status =
      execute_hfvc(task, *robot, options, synthesizer, out.result, observer);
  EXPECT_TRUE(status.is_ok()) << status.message();
  std::printf(
      "%-14s slot %2d face %d: %s (%s), pos %.1f mm rot %.1f deg ADD %.1f mm, %.2f s, "
      "%d steps, %d force, %d failures, satisfied %d\n",
      parameter_type_name(out.parameter).c_str(), slot, face, execution_end_name(out.result.end),
      out.result.reason.c_str(), out.result.position_error * 1e3,
      out.result.rotation_error * 180 / M_PI, out.result.add * 1e3, out.result.duration,
      out.result.control_steps, out.result.force_controlled_steps, out.result.synthesis_failures,
      out.result.precondition_satisfied);
  return out;
}

// Subgoal slots (skill_parameters.hpp): translations 3·direction + rotation, directions +x, −x,
// +y, −y, rotations −30°, 0, +30°; tips 12 + 2·axis (+1 for −90°).
constexpr int kPlusY = 7;
constexpr double kLeftWall = -0.2375;  // the default shelf's inner length is 0.475 m

TEST(SkillExecution, PushesABoxAlongTheFloor) {
  // Into the shelf, pushing low and off-centre on the front face, from two poses.
  // (x, y, mass) of a 6 × 5 × 5 cm box whose front face is square to the push.
  const Vector3d size(0.06, 0.05, 0.05);
  for (const Vector3d& start : {Vector3d(-0.05, 0.05, 0.2), Vector3d(0.06, 0.07, 0.4)}) {
    const Scene scene = shelf_with(ObjectShape::kCuboid, size, start.z(), start.x(), start.y());
    const SkillRun r = run(scene, kPlusY, 3, Vector3d(0.015, -0.025, -0.01));
    EXPECT_EQ(r.parameter.motion, MotionType::kPush);
    EXPECT_TRUE(r.result.precondition_satisfied) << r.result.reason;
    EXPECT_EQ(r.result.end, ExecutionEnd::kStalled);
    // Every floor corner slides; nothing touches a wall.
    ASSERT_EQ(r.result.contacts.size(), 4u);
    for (const EnvironmentContact& c : r.result.contacts) EXPECT_EQ(c.mode, ContactMode::kSliding);
  }
}

TEST(SkillExecution, SlidesABoxAlongTheLeftWall) {
  for (const Vector3d& size : {Vector3d(0.06, 0.05, 0.05), Vector3d(0.05, 0.06, 0.055)}) {
    const Scene scene = shelf_with(ObjectShape::kCuboid, size, 0.2, kLeftWall + size.x() / 2, 0.05);
    const SkillRun r = run(scene, kPlusY, 3, Vector3d(-size.x() / 4, -size.y() / 2, -0.01));
    EXPECT_EQ(r.parameter.motion, MotionType::kPush);  // the appendix's verb: normal along motion
    EXPECT_TRUE(r.result.precondition_satisfied) << r.result.reason;
    int wall = 0;
    for (const EnvironmentContact& c : r.result.contacts) {
      EXPECT_EQ(c.mode, ContactMode::kSliding);
      wall += c.n_W.x() > 0.9;
    }
    EXPECT_EQ(wall, 4);  // the box's left face slides along the wall
  }
}

TEST(SkillExecution, PivotsAFlatBoxUpAgainstTheLeftWall) {
  // Pushed high on its right face, a flat box against the wall stands up on its left face: its
  // bottom-left edge slides away from the wall while its top-left edge slides down the wall.
  for (const Vector3d& size : {Vector3d(0.09, 0.06, 0.03), Vector3d(0.10, 0.06, 0.035)}) {
    const Scene scene = shelf_with(ObjectShape::kCuboid, size, 0.1, kLeftWall + size.x() / 2, 0.07);
    const SkillRun r = run(scene, 15, 0, Vector3d(size.x() / 2, 0, size.z() / 4));
    EXPECT_EQ(r.parameter.motion, MotionType::kTopple);  // the appendix's verb: new stable pose
    EXPECT_TRUE(r.parameter.subgoal.against_wall);
    EXPECT_TRUE(r.result.precondition_satisfied) << r.result.reason;
    EXPECT_GT(r.result.force_controlled_steps, r.result.control_steps / 2);
  }
}

TEST(SkillExecution, TopplesATallBoxOverItsBackEdge) {
  for (const Vector3d& size : {Vector3d(0.05, 0.05, 0.10), Vector3d(0.06, 0.05, 0.11)}) {
    const Scene scene = shelf_with(ObjectShape::kCuboid, size, 0.3, 0.0, 0.04);
    const SkillRun r = run(scene, 13, 3, Vector3d(0, -0.025, size.z() / 4));
    EXPECT_EQ(r.parameter.motion, MotionType::kTopple);
    EXPECT_TRUE(r.result.precondition_satisfied) << r.result.reason;
    // The back edge sticks, the front edge separates.
    int sticking = 0, separating = 0;
    for (const EnvironmentContact& c : r.result.contacts) {
      sticking += c.mode == ContactMode::kSticking;
      separating += c.mode == ContactMode::kSeparating;
    }
    EXPECT_EQ(sticking, 2);
    EXPECT_EQ(separating, 2);
  }
}

TEST(SkillExecution, PivotsABoxByAnOffCentrePush) {
  // Pushed into the shelf left of its centre, a box turns clockwise (the push's moment about the
  // floor's friction centre, −z) and reaches the −30° subgoal; pushed right of its centre it
  // reaches the +30° one, its mirror image, with the same errors. Under the pivot's minimal split
  // (velocity control along the box's free motions on the floor, force in the rest) every force
  // step balances. Under maximum velocity control the force step finds no exactly balancing
  // forces once the face has turned off square (the patch cannot hold the moment) and commands
  // the least-violating force for most of the motion; the skill goes on (the termination rule
  // judges the progress) and ends by that rule.
  const Vector3d size(0.06, 0.05, 0.05);
  const Scene scene = shelf_with(ObjectShape::kCuboid, size, 0.2, 0.0, 0.05);
  for (HfvcSplit split : {HfvcSplit::kMinimal, HfvcSplit::kMaximal}) {
    SCOPED_TRACE(hfvc_split_name(split));
    ExecutionOptions options;
    options.split_pivot = split;
    options.max_synthesis_failures = 20;  // infeasible force steps do not count towards it
    std::array<SkillRun, 2> runs;
    for (int side = 0; side < 2; ++side) {
      int run_length = 0, longest = 0;
      const ExecutionObserver watch = [&](const ExecutionStep& s) {
        if (s.report == nullptr) return;
        run_length = s.report->force_infeasible ? run_length + 1 : 0;
        longest = std::max(longest, run_length);
      };
      const double x = side == 0 ? -0.015 : 0.015;
      runs[side] = run(scene, side == 0 ? kPlusY - 1 : kPlusY + 1, 3, Vector3d(x, -0.025, -0.01),
                       {}, options, watch);
      const ExecutionResult& r = runs[side].result;
      EXPECT_EQ(runs[side].parameter.motion, MotionType::kPivot);
      EXPECT_TRUE(r.within_tolerance) << r.reason;
      EXPECT_EQ(r.end, ExecutionEnd::kStalled) << r.reason;
      EXPECT_EQ(r.infeasible_force_steps, r.synthesis_failures);
      if (split == HfvcSplit::kMinimal) {
        EXPECT_EQ(r.infeasible_force_steps, 0);
        EXPECT_EQ(r.force_controlled_steps, r.control_steps);
      } else {
        EXPECT_GT(longest, options.max_synthesis_failures);
      }
    }
    EXPECT_NEAR(runs[0].result.position_error, runs[1].result.position_error, 1e-4);
    EXPECT_NEAR(runs[0].result.rotation_error, runs[1].result.rotation_error, 1e-3);
  }
}

TEST(SkillExecution, AHeavyBoxDraggedFromAboveSlidesOnceTheHandsForceHasBuiltUp) {
  // Dragged by its top face, a box slides once the hand's push along the floor passes the floor's
  // friction, mu_floor (m g + N) with N the hand's press (mu_floor = 0.5, the hand's mu = 1: N at
  // least m g, so at least m g in all). The velocity-controlled drive builds that push as its
  // reference leads the hand (300 N/m at 5 cm/s: 15 N/s), about half a second for 0.7 kg: longer
  // than the rule's grace (0.3 s) and stall time (0.1 s). The rule counts the hand's growing force
  // as progress; without that the heavy box is given up before it moves, the light one is not.
  const Vector3d size(0.08, 0.08, 0.04);
  for (const double mass : {0.1, 0.7}) {
    SCOPED_TRACE(mass);
    const Scene scene = shelf_with(ObjectShape::kCuboid, size, mass, 0.0, 0.08);
    double peak_push = 0.0;
    const ExecutionObserver watch = [&](const ExecutionStep& s) {
      if (s.report != nullptr)
        peak_push = std::max(peak_push, s.observation->wrench_W.head<2>().norm());
    };
    const SkillRun grown = run(scene, 1, 4, Vector3d(0, 0, size.z() / 2), {}, {}, watch);
    EXPECT_EQ(grown.parameter.motion, MotionType::kSlide);
    EXPECT_TRUE(grown.result.within_tolerance) << grown.result.reason;
    EXPECT_GT(peak_push, 0.5 * 2 * mass * 9.81 * 0.95);  // what sliding it took, at the least
    ExecutionOptions without;
    without.force_improvement = 0.0;
    const SkillRun given_up = run(scene, 1, 4, Vector3d(0, 0, size.z() / 2), {}, without);
    if (mass < 0.5) {
      EXPECT_TRUE(given_up.result.within_tolerance) << given_up.result.reason;
    } else {
      EXPECT_EQ(given_up.result.end, ExecutionEnd::kStalled);
      EXPECT_FALSE(given_up.result.within_tolerance);
      EXPECT_LT(
          (given_up.result.X_WO_reached.translation() - given_up.result.X_WO_start.translation())
              .norm(),
          0.005);
    }
  }
}

TEST(SkillExecution, InfeasibleParametersFailCleanlyWithAReason) {
  const Vector3d size(0.06, 0.05, 0.05);
  // A contact on the face resting on the floor.
  Scene scene = shelf_with(ObjectShape::kCuboid, size, 0.2, 0.0, 0.06);
  SkillRun r = run(scene, kPlusY, 5, Vector3d(0, 0, -0.025));
  EXPECT_EQ(r.result.end, ExecutionEnd::kRejected);
  EXPECT_NE(r.result.reason.find("no room for the fingertip"), std::string::npos);
  EXPECT_NE(r.result.reason.find("floor"), std::string::npos) << r.result.reason;
  EXPECT_FALSE(r.result.precondition_satisfied);
  // A contact on the hidden side: the face against the left wall.
  scene = shelf_with(ObjectShape::kCuboid, size, 0.2, kLeftWall + size.x() / 2, 0.06);
  r = run(scene, kPlusY, 1, Vector3d(-0.03, 0, 0));
  EXPECT_EQ(r.result.end, ExecutionEnd::kRejected);
  EXPECT_NE(r.result.reason.find("left wall"), std::string::npos) << r.result.reason;
  // Pushing into the wall: the box cannot move, the rule ends it, the label is false.
  r = run(scene, kPlusY, 0, Vector3d(0.03, 0, 0.01));  // the push's own subgoal is filtered...
  HfvcParameter into_wall = r.parameter;
  into_wall.subgoal.X_WO.translation().x() -= 0.03;  // ...so aim 3 cm into the wall by hand
  std::unique_ptr<SimSkillRobot> robot;
  ASSERT_TRUE(SimSkillRobot::create(scene, {}, robot).is_ok());
  ExecutionTask task;
  task.object = true_primitive(scene.objects[0]);
  task.planes = shelf_planes(scene.shelf);
  task.parameter = into_wall;
  task.mass = 0.2;
  HfvcSynthesizer synthesizer;
  ExecutionResult result;
  ASSERT_TRUE(execute_hfvc(task, *robot, {}, synthesizer, result).is_ok());
  EXPECT_FALSE(result.precondition_satisfied);
  EXPECT_FALSE(result.reason.empty());
  EXPECT_LT(result.duration, 2.0);
  EXPECT_LT(std::abs(robot->true_X_WO().translation().x() - task.object.X_WO.translation().x()),
            0.002);  // the wall held it
}

TEST(SkillExecution, TheLoopIsBoundedByTheTimeLimit) {
  const Scene scene = shelf_with(ObjectShape::kCuboid, Vector3d(0.06, 0.05, 0.05), 0.2, 0, 0.05);
  ExecutionOptions options;
  options.time_limit = 0.4;
  const SkillRun r = run(scene, kPlusY, 3, Vector3d(0.015, -0.025, -0.01), {}, options);
  EXPECT_EQ(r.result.end, ExecutionEnd::kTimeLimit);
  EXPECT_NE(r.result.reason.find("time limit"), std::string::npos);
  EXPECT_LE(r.result.duration - r.result.approach_duration, 0.4 + 1e-9);
  EXPECT_FALSE(r.result.precondition_satisfied);
}

TEST(SkillExecution, TheSameSeedGivesTheSameExecution) {
  // With perception-like noise on the fed-back pose: the noise is seeded.
  const Scene scene = shelf_with(ObjectShape::kCuboid, Vector3d(0.06, 0.05, 0.05), 0.2, 0, 0.05);
  SimSkillRobotOptions noisy;
  noisy.position_noise = 0.0005;
  noisy.rotation_noise = 0.005;
  noisy.seed = 7;
  const SkillRun a = run(scene, kPlusY, 3, Vector3d(0.015, -0.025, -0.01), noisy);
  const SkillRun b = run(scene, kPlusY, 3, Vector3d(0.015, -0.025, -0.01), noisy);
  noisy.seed = 8;
  const SkillRun c = run(scene, kPlusY, 3, Vector3d(0.015, -0.025, -0.01), noisy);
  EXPECT_TRUE(a.result.X_WO_reached.matrix() == b.result.X_WO_reached.matrix());
  EXPECT_EQ(a.result.control_steps, b.result.control_steps);
  EXPECT_FALSE(a.result.X_WO_reached.matrix() == c.result.X_WO_reached.matrix());
  EXPECT_TRUE(a.result.precondition_satisfied) << a.result.reason;
}

TEST(SkillExecution, OneExecutionIsOneLogThatDecodes) {
  const Scene scene = shelf_with(ObjectShape::kCuboid, Vector3d(0.06, 0.05, 0.05), 0.2, 0, 0.05,
                                 0.0, false, /*arm=*/true);
  const ObjectPrimitive object = true_primitive(scene.objects[0]);
  const std::vector<EnvironmentPlane> planes = shelf_planes(scene.shelf);
  std::vector<HfvcParameter> parameters;
  ASSERT_TRUE(generate_parameters(object, planes, {}, parameters).is_ok());
  int index = -1;
  for (std::size_t i = 0; i < parameters.size(); ++i)
    if (parameters[i].subgoal.slot == kPlusY && parameters[i].contact.face == 3 &&
        parameters[i].contact.p_OC.z() < 0 && parameters[i].contact.p_OC.x() > 0)
      index = static_cast<int>(i);
  ASSERT_GE(index, 0);
  const std::string path = std::string(PIVOT_TEST_LOG_DIR) + "/skill_push.mcap";
  ExecutionResult result;
  {
    std::unique_ptr<SimSkillRobot> robot;
    ASSERT_TRUE(SimSkillRobot::create(scene, {}, robot).is_ok());
    ExecutionTask task{object, planes, parameters[index], 0.2};
    HfvcSynthesizer synthesizer;
    logs::Recorder rec;
    ASSERT_TRUE(rec.open(path).is_ok());
    ASSERT_TRUE(execute_and_log(task, index, *robot, {}, synthesizer, &rec, 0, result).is_ok());
    ASSERT_TRUE(rec.close().is_ok());
    EXPECT_TRUE(robot->data().arm_tracking);  // the Panda followed the fingertip
  }
  EXPECT_TRUE(result.precondition_satisfied) << result.reason;
  logs::McapReader reader;
  ASSERT_TRUE(reader.open(path).is_ok());
  int steps = 0, hfvc = 0, world = 0, results = 0;
  pivot::SkillResult logged;
  ASSERT_TRUE(reader
                  .read_messages({},
                                 [&](const logs::MessageEvent& e) {
                                   const auto& bytes = e.message.data;
                                   const int n = static_cast<int>(bytes.size());
                                   if (e.channel.topic == "/skill/step") {
                                     pivot::HfvcStep m;
                                     EXPECT_TRUE(m.ParseFromArray(bytes.data(), n));
                                     ++steps;
                                     hfvc += m.phase() == "hfvc";
                                   } else if (e.channel.topic == "/sim/world") {
                                     ++world;
                                   } else if (e.channel.topic == "/skill/result") {
                                     EXPECT_TRUE(logged.ParseFromArray(bytes.data(), n));
                                     ++results;
                                   }
                                   return true;
                                 })
                  .is_ok());
  EXPECT_EQ(results, 1);
  EXPECT_EQ(world, steps + 1);  // the start, then every step
  // The HFVC phase logs one step per synthesis: the steps taken plus the one that ended it.
  EXPECT_EQ(hfvc, result.control_steps + 1);
  EXPECT_EQ(logged.parameter_index(), index);
  EXPECT_EQ(logged.precondition_satisfied(), result.precondition_satisfied);
  EXPECT_DOUBLE_EQ(logged.add(), result.add);
  EXPECT_EQ(logged.end(), "stalled");
  EXPECT_EQ(logged.contacts_size(), 4);
  EXPECT_EQ(logged.contacts(0).mode(), "sliding");
}

// The Est-Primitive scorer's world: boards behind the planes, the primitive on them. A box set
// down on the true shelf's planes rests where the shelf itself holds it, without a jump also when
// the estimate puts it 4 mm into the floor (it is lifted out first); no floor, no world.
TEST(EstimatedScorer, TheBoardsHoldTheObjectWhereTheShelfDoes) {
  const Vector3d size(0.06, 0.05, 0.05);
  const Scene scene = shelf_with(ObjectShape::kCuboid, size, 0.2, 0.0, 0.06);
  const ObjectPrimitive truth = true_primitive(scene.objects[0]);
  const std::vector<EnvironmentPlane> planes = shelf_planes(scene.shelf);
  for (const double sunk : {0.0, 0.004}) {
    SCOPED_TRACE(sunk);
    ObjectPrimitive estimate = truth;
    estimate.X_WO.translation().z() -= sunk;
    PhysicsModel world;
    ASSERT_TRUE(estimated_world(estimate, planes, 0.2, {}, world).is_ok());
    PhysicsData d(world);
    double fastest = 0.0;  // the engine would push a sunk box out at ~0.4 m/s: a jump
    for (int i = 0; i < 50; ++i) {
      ASSERT_TRUE(step(world, d).is_ok());
      fastest = std::max(fastest, d.V_WB[0].head<3>().norm());
    }
    EXPECT_NEAR((d.X_WO(world, 0).translation() - truth.X_WO.translation()).norm(), 0.0, 0.001);
    EXPECT_LT(fastest, 0.02);
  }
  std::vector<EnvironmentPlane> walls(planes.begin() + 1, planes.end());
  PhysicsModel world;
  const Status s = estimated_world(truth, walls, 0.2, {}, world);
  EXPECT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("no floor"), std::string::npos) << s.message();
}

// On an estimate that is the truth, each parameter's score is what executing it in the shelf
// gives (the same engine, the shelf's own boards against boards behind its planes): 1 where the
// skill reached its subgoal, 0 where it did not, and both occur. A pick-and-place is not its to
// score.
TEST(EstimatedScorer, ScoresEachParameterByWhetherItsExecutionReachesTheSubgoal) {
  const Vector3d size(0.06, 0.05, 0.05);
  const Scene scene = shelf_with(ObjectShape::kCuboid, size, 0.2, kLeftWall + 0.05, 0.06);
  const ObjectPrimitive object = true_primitive(scene.objects[0]);
  const std::vector<EnvironmentPlane> planes = shelf_planes(scene.shelf);
  std::vector<HfvcParameter> parameters;
  ASSERT_TRUE(generate_parameters(object, planes, ParameterOptions{}, parameters).is_ok());
  std::vector<PlannerAction> actions;
  for (std::size_t i = 0; i < parameters.size(); i += 7) {
    PlannerAction a;
    a.hfvc = parameters[i];
    actions.push_back(a);
  }
  ASSERT_GE(actions.size(), 20u);
  EstimatedScorerOptions eo;
  eo.mass = 0.2;
  eo.time_limit = 6.0;
  EstimatedPrimitiveScorer scorer(eo);
  const PlanningScene ps{object, planes, {}, {}};
  std::vector<double> p(actions.size(), -1.0);
  ASSERT_TRUE(scorer.score(ps, actions, p).is_ok());
  EXPECT_EQ(scorer.executions(), actions.size());
  int reached = 0;
  for (std::size_t i = 0; i < actions.size(); ++i) {
    SimSkillRobotOptions ro;
    ro.with_arm = false;
    std::unique_ptr<SimSkillRobot> robot;
    ASSERT_TRUE(SimSkillRobot::create(scene, ro, robot).is_ok());
    ExecutionTask task;
    task.object = object;
    task.planes = planes;
    task.parameter = actions[i].hfvc;
    task.mass = 0.2;
    HfvcSynthesizer synthesizer;
    ExecutionResult r;
    ASSERT_TRUE(execute_hfvc(task, *robot, {}, synthesizer, r).is_ok());
    EXPECT_EQ(p[i], r.within_tolerance ? 1.0 : 0.0)
        << parameter_type_name(actions[i].hfvc) << " slot " << actions[i].hfvc.subgoal.slot << ": "
        << r.reason;
    reached += r.within_tolerance;
  }
  EXPECT_GT(reached, 0);
  EXPECT_LT(reached, static_cast<int>(actions.size()));
  EXPECT_EQ(scorer.reached(), static_cast<std::uint64_t>(reached));
  PlannerAction pick;
  pick.kind = ActionKind::kPickPlace;
  pick.scored = false;
  double q = 0;
  EXPECT_FALSE(
      scorer.score(ps, std::span<const PlannerAction>(&pick, 1), std::span<double>(&q, 1)).is_ok());
}

}  // namespace
}  // namespace pivot::sim
