// Tasks and the task loop: sampled goals checked against geometry computed here from the box's
// corners (not the sampler's own extents), task files and their errors, the goal-directed subgoal
// and the goal's re-expression in a perceived frame against hand-derived cases, and closed-loop
// runs (a push to a goal that must succeed, bad goals, the same task giving the same log bytes).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <set>
#include <sstream>

#include "engine_scorer.hpp"
#include "pivot/inference/engine.hpp"
#include "pivot/inference/weights.hpp"
#include "pivot/logs/recorder.hpp"
#include "pivot/parameter_encoding.hpp"
#include "pivot/planner.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/skill_robot.hpp"
#include "pivot/sim/task.hpp"
#include "task_memory.hpp"

namespace pivot::sim {
namespace {

using Eigen::Vector3d;

// Surface points of the primitive at X: a cuboid's 8 corners, a cylinder's rims at 720 angles.
std::vector<Vector3d> hull_points(const ObjectPrimitive& o, const Eigen::Isometry3d& X) {
  std::vector<Vector3d> out;
  const Vector3d h = 0.5 * o.dimensions;
  if (o.type == PrimitiveType::kCuboid) {
    for (int i = 0; i < 8; ++i)
      out.push_back(X * Vector3d((i & 1 ? 1 : -1) * h.x(), (i & 2 ? 1 : -1) * h.y(),
                                 (i & 4 ? 1 : -1) * h.z()));
  } else {
    for (int k = 0; k < 720; ++k) {
      const double a = 2 * M_PI * k / 720;
      for (double z : {-h.z(), h.z()})
        out.push_back(X * Vector3d(h.x() * std::cos(a), h.x() * std::sin(a), z));
    }
  }
  return out;
}

// Least signed distance of the primitive's surface above a plane.
double clearance(const ObjectPrimitive& o, const Eigen::Isometry3d& X, const EnvironmentPlane& p) {
  double d = 1e9;
  for (const Vector3d& q : hull_points(o, X)) d = std::min(d, p.normal_W.dot(q) - p.offset);
  return d;
}

bool over_patch(const EnvironmentPlane& p, const Vector3d& c) {
  const Vector3d r = c - p.centre_W;
  return std::abs(r.dot(p.axis_u_W)) <= p.half_size(0) &&
         std::abs(r.dot(p.axis_v_W)) <= p.half_size(1);
}

TEST(TaskSampling, SegmentsFollowTheSeedAndGoalsRestClearOfTheShelf) {
  const TaskSamplerOptions options;
  for (std::uint64_t seed = 1; seed <= 24; ++seed) {
    Task task, again;
    ASSERT_TRUE(sample_task(seed, options, task).is_ok()) << seed;
    ASSERT_TRUE(sample_task(seed, options, again).is_ok());
    EXPECT_EQ(task_to_json(task), task_to_json(again)) << "seed " << seed << " is not reproducible";
    EXPECT_TRUE(check_goal(task).is_ok());
    const ObjectPrimitive o = true_primitive(task.scene.objects[0]);
    // The stable pose changes exactly when the seed's bit 2 asks for it.
    EXPECT_EQ(task.same_stable_pose, !(seed & 4));
    EXPECT_EQ(stable_pose(o, o.X_WO) == stable_pose(o, task.X_WO_goal), task.same_stable_pose)
        << "seed " << seed;
    const std::vector<EnvironmentPlane> planes = shelf_planes(task.scene.shelf);
    // Resting on the floor (to 1e-9 m), inside its patch, on a face: a box's principal axis or a
    // cylinder's axis vertical (standing) or level (lying), as the start does; a box tilted on an
    // edge in the middle of the shelf falls over.
    EXPECT_NEAR(clearance(o, task.X_WO_goal, planes.front()), 0.0, 1e-9) << seed;
    const Vector3d up = planes.front().normal_W;
    for (const Eigen::Isometry3d& X : {o.X_WO, task.X_WO_goal}) {
      const Vector3d c = (X.linear().transpose() * up).cwiseAbs();
      if (o.type == PrimitiveType::kCuboid)
        EXPECT_NEAR(c.maxCoeff(), 1.0, 1e-6) << "seed " << seed << ": not resting on a face";
      else
        EXPECT_NEAR(c.z() * (1 - c.z()), 0.0, 1e-6) << "seed " << seed << ": tilted cylinder";
    }
    EXPECT_TRUE(over_patch(planes.front(), task.X_WO_goal.translation()));
    // At a wall: one wall 5 mm away; in the middle: every wall in front of it at least 2 cm away.
    // (Only the walls the centre is in front of and over: not a divider's far face.)
    double nearest = 1e9;
    const Vector3d c = task.X_WO_goal.translation();
    for (const EnvironmentPlane& p : planes) {
      if (p.role == PlaneRole::kFloor || p.normal_W.dot(c) - p.offset <= 0 || !over_patch(p, c))
        continue;
      const double d = clearance(o, task.X_WO_goal, p);
      EXPECT_GT(d, -1e-9) << "seed " << seed << " goal inside a wall";
      nearest = std::min(nearest, d);
    }
    if (seed & 2)
      EXPECT_LE(nearest, options.wall_gap + 1e-6) << seed;
    else
      EXPECT_GE(nearest, options.middle_clearance - 1e-6) << seed;
  }
}

// A divider spans the shelf's depth and height, so a goal past it is out of every skill's reach:
// the start's and the goal's centres lie on the same side of the divider's faces.
TEST(TaskSampling, GoalsStayOnTheStartsSideOfADivider) {
  int divided = 0;
  for (std::uint64_t seed = 1; seed <= 160; ++seed) {
    Task task;
    ASSERT_TRUE(sample_task(seed, {}, task).is_ok()) << seed;
    if (task.scene.shelf.variant != ShelfVariant::kMiddleWall) continue;
    ++divided;
    const Vector3d a = task.scene.objects[0].X_WO.translation(), b = task.X_WO_goal.translation();
    for (const EnvironmentPlane& p : shelf_planes(task.scene.shelf)) {
      if (p.role != PlaneRole::kMiddleWall) continue;
      EXPECT_GT((p.normal_W.dot(a) - p.offset) * (p.normal_W.dot(b) - p.offset), 0.0)
          << "seed " << seed << ": the goal is past the divider";
    }
  }
  EXPECT_GE(divided, 10) << "too few divided shelves among the seeds to test";
}

// A box of the given size, its axes along the shelf's, centred at p_SO in the shelf frame S.
ObjectPrimitive upright_box(const Vector3d& dimensions, const Eigen::Isometry3d& X_WS,
                            const Vector3d& p_SO) {
  ObjectPrimitive box;
  box.type = PrimitiveType::kCuboid;
  box.dimensions = dimensions;
  Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
  X_SO.translation() = p_SO;
  box.X_WO = X_WS * X_SO;
  return box;
}

// A box 10 cm tall standing 6 cm inside the shelf's open front: toppled towards the opening (a
// B.1 subgoal whose centre stays over the floor) it would lie 4 cm over the floor's edge. Measured
// here from the box's corners in the shelf frame (the front edge is S y = 0): with the limit off
// some subgoals hang more than a quarter of the box over the edge; with the default limit none
// does.
TEST(HfvcActions, NoSubgoalLeavesTheObjectHangingOverTheOpenFront) {
  Scene scene;
  scene.shelf.variant = ShelfVariant::kBackWall;
  const std::vector<EnvironmentPlane> planes = shelf_planes(scene.shelf);
  const Eigen::Isometry3d X_WS = scene.shelf.X_WS();
  const ObjectPrimitive box =
      upright_box(Vector3d(0.06, 0.05, 0.10), X_WS, Vector3d(0.08, 0.085, 0.05));
  const auto overhang = [&](const Eigen::Isometry3d& X_WO) {
    double lo = 1e9, hi = -1e9;
    ObjectPrimitive b = box;
    b.X_WO = X_WO;
    for (const Vector3d& p : hull_points(b, X_WO)) {
      const double y = (X_WS.inverse() * p).y();
      lo = std::min(lo, y), hi = std::max(hi, y);
    }
    return std::max(0.0, -lo) / (hi - lo);
  };
  const FingertipSpec tip = skill_fingertip();
  HfvcActionGenerator generator(0.5 * tip.box_size.z(), 0.5 * tip.box_size.head<2>().minCoeff());
  generator.set_topple_edge_margin(-1.0);  // the overhang limit alone
  std::vector<PlannerAction> actions;
  const auto worst = [&](double limit) {
    generator.set_overhang_limit(limit);
    EXPECT_TRUE(generator.actions(box, planes, 1, actions).is_ok());
    EXPECT_FALSE(actions.empty());
    double w = 0;
    for (const PlannerAction& a : actions) w = std::max(w, overhang(a.X_WO_next));
    return w;
  };
  EXPECT_NEAR(worst(1.0), 0.4, 1e-6) << "the premise: the forward topple, 4 of its 10 cm over";
  EXPECT_LE(worst(0.25), 0.25 + 1e-9);
}

// open_edge_clearance against the shelf's own geometry (S: the front edge at y = 0, the back at
// y = depth): a cylinder lying along S x, 4 cm from the back wall's plane. With the back wall the
// only open edge is the front, as far as the can's near side is from y = 0; without it, the back
// edge is open and nearer. The side walls never count (the can lies 2 cm from the left one).
TEST(HfvcActions, OpenEdgeClearanceCountsOnlyEdgesWithoutAWall) {
  for (const ShelfVariant variant : {ShelfVariant::kBackWall, ShelfVariant::kNoBackWall}) {
    Scene scene;
    scene.shelf.variant = variant;
    const std::vector<EnvironmentPlane> planes = shelf_planes(scene.shelf);
    const Eigen::Isometry3d X_WS = scene.shelf.X_WS();
    ObjectPrimitive can;
    can.type = PrimitiveType::kCylinder;
    can.dimensions = Vector3d(0.07, 0.07, 0.10);  // diameter 7 cm, 10 cm long
    Eigen::Isometry3d X_SO = Eigen::Isometry3d::Identity();
    X_SO.linear() = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitY()).toRotationMatrix();
    const double y = scene.shelf.depth - 0.04 - 0.035;
    X_SO.translation() = Vector3d(-0.5 * scene.shelf.inner_length + 0.02 + 0.05, y, 0.035);
    can.X_WO = X_WS * X_SO;
    double front = 1e9, back = 1e9;  // measured on the can's rims
    for (const Vector3d& p : hull_points(can, can.X_WO)) {
      const Vector3d p_S = X_WS.inverse() * p;
      front = std::min(front, p_S.y());
      back = std::min(back, scene.shelf.depth - p_S.y());
    }
    ASSERT_NEAR(back, 0.04, 1e-4) << "the premise";
    const double expected = variant == ShelfVariant::kBackWall ? front : back;
    EXPECT_NEAR(open_edge_clearance(can, can.X_WO, planes), expected, 1e-3)
        << (variant == ShelfVariant::kBackWall ? "back wall" : "no back wall");
  }
}

// The same box, 6 cm inside the open front: its topple towards the opening lands 4 cm over the
// edge. With the topple margin off, some topple lands within 3 cm of the front edge (measured on
// the corners); with the default 3 cm, none does, and the topples that keep clear remain.
TEST(HfvcActions, NoToppleLandsNearAnOpenEdge) {
  Scene scene;
  scene.shelf.variant = ShelfVariant::kBackWall;
  const std::vector<EnvironmentPlane> planes = shelf_planes(scene.shelf);
  const Eigen::Isometry3d X_WS = scene.shelf.X_WS();
  const ObjectPrimitive box =
      upright_box(Vector3d(0.06, 0.05, 0.10), X_WS, Vector3d(0.08, 0.085, 0.05));
  const auto front_gap = [&](const Eigen::Isometry3d& X_WO) {
    double lo = 1e9;
    for (const Vector3d& p : hull_points(box, X_WO)) lo = std::min(lo, (X_WS.inverse() * p).y());
    return lo;
  };
  const FingertipSpec tip = skill_fingertip();
  HfvcActionGenerator generator(0.5 * tip.box_size.z(), 0.5 * tip.box_size.head<2>().minCoeff());
  generator.set_overhang_limit(1.0);
  std::vector<PlannerAction> actions;
  const auto topples = [&](double margin, double& nearest) {
    generator.set_topple_edge_margin(margin);
    EXPECT_TRUE(generator.actions(box, planes, 1, actions).is_ok());
    int n = 0;
    nearest = 1e9;
    for (const PlannerAction& a : actions)
      if (a.hfvc.motion == MotionType::kTopple)
        ++n, nearest = std::min(nearest, front_gap(a.X_WO_next));
    return n;
  };
  double nearest_off = 0, nearest_on = 0;
  const int off = topples(-1.0, nearest_off), on = topples(0.03, nearest_on);
  EXPECT_LT(nearest_off, 0.03) << "the premise: a topple lands near the edge";
  EXPECT_GT(on, 0) << "the topples away from the edge stay";
  EXPECT_LT(on, off);
  EXPECT_GE(nearest_on, 0.03 - 1e-6);
}

// The task loop's memory (task_memory.hpp) on hand-built actions, every probability 1 before it:
// a missed skill halves only actions like it (start, contact and motion); a topple that did not
// tip the object halves every topple turning it the same way from a start within 5 cm, wherever it
// touches, and nothing else; a skill that did not move the object halves every action into its
// subgoal from the same start, wherever it touches; each failure halves once.
TEST(TaskMemory, FailuresDiscountTheActionsTheyTellAbout) {
  const ObjectPrimitive box = upright_box(Vector3d(0.06, 0.05, 0.10), Eigen::Isometry3d::Identity(),
                                          Vector3d(0, 0.4, 0.15));
  const Eigen::Isometry3d X0 = box.X_WO;
  const auto shifted = [](const Eigen::Isometry3d& X, double dx) {
    Eigen::Isometry3d out = X;
    out.translation().x() += dx;
    return out;
  };
  // Tipped a quarter turn about the back bottom edge (world x), and the other way.
  const auto tipped = [&](const Eigen::Isometry3d& X, double sign) {
    const Vector3d edge = X * Vector3d(0, sign * 0.025, -0.05);
    Eigen::Isometry3d turn = Eigen::Isometry3d::Identity();
    turn.linear() = Eigen::AngleAxisd(-sign * M_PI / 2, Vector3d::UnitX()).toRotationMatrix();
    return Eigen::Translation3d(edge) * turn * Eigen::Translation3d(-edge) * X;
  };
  const auto action = [](MotionType motion, const Vector3d& p_OC,
                         const Eigen::Isometry3d& subgoal) {
    PlannerAction a;
    a.hfvc.motion = motion;
    a.hfvc.contact.p_OC = p_OC;
    a.hfvc.subgoal.X_WO = subgoal;
    return a;
  };
  const Vector3d front_top(0, -0.025, 0.04), top_centre(0, 0, 0.05), side(0.03, 0, 0);
  FeasibleScorer feasible;
  const auto scores = [&](RememberingScorer& memory, const Eigen::Isometry3d& X_WO,
                          const std::vector<PlannerAction>& actions) {
    ObjectPrimitive state = box;
    state.X_WO = X_WO;
    const PlanningScene scene{state, {}, {}, {}, Vector3d::Zero()};
    std::vector<double> p(actions.size());
    EXPECT_TRUE(memory.score(scene, actions, p).is_ok());
    return p;
  };
  using Kind = RememberingScorer::Kind;
  {
    RememberingScorer memory(feasible);
    memory.remember(X0, X0 * front_top, tipped(X0, 1), Kind::kDidNotTopple);
    const Eigen::Isometry3d X4 = shifted(X0, 0.04), X6 = shifted(X0, 0.06);
    const std::vector<double> p =
        scores(memory, X4,
               {action(MotionType::kTopple, top_centre, tipped(X4, 1)),   // elsewhere, the same way
                action(MotionType::kTopple, top_centre, tipped(X4, -1)),  // the other way
                action(MotionType::kPush, front_top, shifted(X4, 0.05))});  // not a topple
    EXPECT_DOUBLE_EQ(p[0], 0.5);
    EXPECT_DOUBLE_EQ(p[1], 1.0);
    EXPECT_DOUBLE_EQ(p[2], 1.0);
    EXPECT_DOUBLE_EQ(
        scores(memory, X6, {action(MotionType::kTopple, top_centre, tipped(X6, 1))})[0], 1.0)
        << "6 cm away: beyond the 5 cm";
    memory.remember(X0, X0 * side, tipped(X0, 1), Kind::kDidNotTopple);
    EXPECT_DOUBLE_EQ(
        scores(memory, X4, {action(MotionType::kTopple, top_centre, tipped(X4, 1))})[0], 0.25)
        << "once per failure";
  }
  {
    RememberingScorer memory(feasible);  // the same failure, only missed: the narrow rule
    memory.remember(X0, X0 * front_top, tipped(X0, 1), Kind::kMissed);
    const Eigen::Isometry3d X2 = shifted(X0, 0.015);
    const std::vector<double> p =
        scores(memory, X2,
               {action(MotionType::kTopple, top_centre, tipped(X2, 1)),
                action(MotionType::kTopple, front_top, tipped(X0, 1) * X0.inverse() * X2)});
    EXPECT_DOUBLE_EQ(p[0], 1.0) << "another contact";
    EXPECT_DOUBLE_EQ(p[1], 0.5) << "the same contact and motion, 1.5 cm from the start";
  }
  {
    RememberingScorer memory(feasible);
    const Eigen::Isometry3d slide = shifted(X0, 0.05);
    memory.remember(X0, X0 * side, slide, Kind::kNoMotion);
    const std::vector<double> p =
        scores(memory, X0,
               {action(MotionType::kPivot, top_centre, slide),          // elsewhere, same subgoal
                action(MotionType::kPush, side, shifted(X0, -0.05))});  // another subgoal
    EXPECT_DOUBLE_EQ(p[0], 0.5);
    EXPECT_DOUBLE_EQ(p[1], 1.0);
    const Eigen::Isometry3d X2 = shifted(X0, 0.02);
    EXPECT_DOUBLE_EQ(
        scores(memory, X2, {action(MotionType::kPivot, top_centre, shifted(X2, 0.05))})[0], 1.0)
        << "2 cm from where it did not move";
  }
}

// The goal-directed topples in the planner's actions: a 6 × 4 × 10 cm box standing in the
// middle of a shelf, its goal lying on its 6 cm side at a 20° yaw, each pre-topple pose (8 cm
// along the goal's long axis, either way) under 10 cm from the start. Off (the default), no action
// is in a goal-directed topple slot; on, the root has the slides to the two pre-topple poses, and
// from the end of either slide (the planner's successor) one action lands within the goal test's
// tolerance. Each passed the generator's checks (room for the hand, the start's balance).
TEST(HfvcActions, GoalTopplesReachALyingGoalThroughAPreTopplePose) {
  Scene scene;
  scene.shelf.variant = ShelfVariant::kBackWall;
  const std::vector<EnvironmentPlane> planes = shelf_planes(scene.shelf);
  const Eigen::Isometry3d X_WS = scene.shelf.X_WS();
  const ObjectPrimitive box =
      upright_box(Vector3d(0.06, 0.04, 0.10), X_WS, Vector3d(-0.02, 0.06, 0.05));
  Eigen::Isometry3d X_Sg = Eigen::Isometry3d::Identity();
  X_Sg.linear() = (Eigen::AngleAxisd(20 * M_PI / 180, Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitY()))
                      .toRotationMatrix();
  X_Sg.translation() = Vector3d(-0.04, 0.10, 0.03);
  const Eigen::Isometry3d X_Wg = X_WS * X_Sg;
  ASSERT_LE(environment_penetration(box, X_Wg, planes), 1e-9) << "the premise: a free goal";
  const FingertipSpec tip = skill_fingertip();
  HfvcActionGenerator generator(0.5 * tip.box_size.z(), 0.5 * tip.box_size.head<2>().minCoeff());
  generator.set_goal(X_Wg);
  std::vector<PlannerAction> actions;
  const auto in_slots = [&](int lo, int hi) {
    int n = 0;
    for (const PlannerAction& a : actions)
      if (a.hfvc.subgoal.slot >= lo && a.hfvc.subgoal.slot <= hi) ++n;
    return n;
  };
  ASSERT_TRUE(generator.actions(box, planes, 0, actions).is_ok());
  EXPECT_EQ(in_slots(kFirstGoalApproachSlot, kGoalToppleSlot), 0);
  generator.set_goal_topples(true);
  ASSERT_TRUE(generator.actions(box, planes, 0, actions).is_ok());
  std::set<int> approach_slots;
  std::vector<Eigen::Isometry3d> ends;
  for (const PlannerAction& a : actions)
    if (a.hfvc.subgoal.slot >= kFirstGoalApproachSlot && a.hfvc.subgoal.slot < kGoalToppleSlot) {
      approach_slots.insert(a.hfvc.subgoal.slot);
      ends.push_back(a.X_WO_next);
    }
  EXPECT_EQ(approach_slots.size(), 2u);
  PlannerOptions options;
  for (const Eigen::Isometry3d& X : ends) {
    ObjectPrimitive there = box;
    there.X_WO = X;
    ASSERT_TRUE(generator.actions(there, planes, 1, actions).is_ok());
    int landing = 0;
    for (const PlannerAction& a : actions)
      if (a.hfvc.motion == MotionType::kTopple && at_goal(box, a.X_WO_next, X_Wg, options))
        ++landing;
    EXPECT_GE(landing, 1) << "no topple from the pre-topple pose lands on the goal";
  }
}

TEST(TaskFiles, RoundTripAndErrorsNameTheField) {
  Task task;
  ASSERT_TRUE(sample_task(3, {}, task).is_ok());
  Task back;
  ASSERT_TRUE(task_from_json(task_to_json(task), back).is_ok());
  EXPECT_LT((back.X_WO_goal.matrix() - task.X_WO_goal.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((back.scene.objects[0].X_WO.matrix() - task.scene.objects[0].X_WO.matrix())
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
  EXPECT_EQ(back.scene.objects[0].name, task.scene.objects[0].name);
  EXPECT_EQ(back.same_stable_pose, task.same_stable_pose);

  const std::string scene = scene_to_json(task.scene);
  const auto with_goal = [&](const std::string& goal) {
    return "{\"scene\": " + scene + ", \"goal\": " + goal + "}";
  };
  const Vector3d p = task.X_WO_goal.translation();
  const auto position = [&](double dx, double dz) {
    std::ostringstream s;
    s.precision(17);
    s << "{\"position\": [" << p.x() + dx << ", " << p.y() << ", " << p.z() + dz
      << "], \"quaternion_xyzw\": [0, 0, 0, 1]}";
    return s.str();
  };
  Task t;
  EXPECT_EQ(task_from_json("{\"scene\": " + scene + "}", t).message(), "task: missing object goal");
  EXPECT_EQ(task_from_json("[1]", t).message(), "task: not a JSON object");
  EXPECT_EQ(
      task_from_json(with_goal("{\"position\": [0, 1], \"quaternion_xyzw\": [0, 0, 0, 1]}"), t)
          .message(),
      "goal.position must be 3 numbers");
  EXPECT_EQ(
      task_from_json(with_goal("{\"position\": [0, 1, 2], \"quaternion_xyzw\": [0, 0, 0, 2]}"), t)
          .message(),
      "goal.quaternion_xyzw must have unit norm");
  const std::string below = task_from_json(with_goal(position(0, -0.03)), t).message();
  EXPECT_NE(below.find("penetrates the shelf"), std::string::npos) << below;
  const std::string outside = task_from_json(with_goal(position(1.0, 0)), t).message();
  EXPECT_NE(outside.find("leaves it"), std::string::npos) << outside;
}

// A box in the middle of the default shelf, on its floor.
struct BoxOnShelf {
  ObjectPrimitive box;
  std::vector<EnvironmentPlane> planes;
  BoxOnShelf() {
    Shelf shelf;
    planes = shelf_planes(shelf);
    box.type = PrimitiveType::kCuboid;
    box.dimensions = Vector3d(0.05, 0.07, 0.10);
    const EnvironmentPlane& floor = planes.front();
    box.X_WO.translation() = floor.centre_W + floor.normal_W * 0.05;
  }
  Eigen::Isometry3d moved(double dx, double dy, double yaw) const {
    Eigen::Isometry3d X = box.X_WO;
    X.translation() += Vector3d(dx, dy, 0);
    X.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix() * X.linear();
    return X;
  }
};

TEST(GoalSubgoal, GoesStraightToTheNearestSymmetricGoal) {
  const BoxOnShelf s;
  const double deg = M_PI / 180;
  Subgoal g;
  ASSERT_TRUE(goal_subgoal(s.box, s.moved(0.05, 0.03, 20 * deg), s.planes, {}, {}, g));
  EXPECT_EQ(g.slot, kGoalSubgoalSlot);
  EXPECT_NEAR(g.planar_rotation, 20 * deg, 1e-9);
  EXPECT_LT((g.X_WO.matrix() - s.moved(0.05, 0.03, 20 * deg).matrix()).cwiseAbs().maxCoeff(), 1e-9);
  // The same box turned 200°: the half turn is a symmetry, so the subgoal turns by 20°.
  ASSERT_TRUE(goal_subgoal(s.box, s.moved(0.05, 0.03, 200 * deg), s.planes, {}, {}, g));
  EXPECT_NEAR(g.planar_rotation, 20 * deg, 1e-9);
  // 90°: not a symmetry of this box and more than 45° of turn.
  EXPECT_FALSE(goal_subgoal(s.box, s.moved(0.05, 0.03, 90 * deg), s.planes, {}, {}, g));
  // The goal frame upside down (π about a horizontal axis, which flips the up axis's sign): the
  // same box in the same stable pose, so a subgoal that reaches the goal over the symmetries (the
  // labels 0..5 of stable_pose differ; before 2026-12-24 this gave no subgoal).
  for (int axis = 0; axis < 2; ++axis) {
    Eigen::Isometry3d flipped = s.moved(0.05, 0.03, 20 * deg);
    flipped.linear() =
        flipped.linear() * Eigen::AngleAxisd(M_PI, Vector3d::Unit(axis)).toRotationMatrix();
    ASSERT_NE(stable_pose(s.box, flipped), stable_pose(s.box, s.box.X_WO));
    ASSERT_TRUE(goal_subgoal(s.box, flipped, s.planes, {}, {}, g));
    const PoseComparison c = compare_object_poses(s.box, g.X_WO, flipped);
    EXPECT_LT(c.position_error, 1e-9);
    EXPECT_LT(c.rotation_error, 1e-6);
    EXPECT_NEAR(std::abs(g.planar_rotation), 20 * deg, 1e-9);
  }
  // Another stable pose: none.
  Eigen::Isometry3d tipped = s.box.X_WO;
  tipped.linear() = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitX()).toRotationMatrix();
  EXPECT_FALSE(goal_subgoal(s.box, tipped, s.planes, {}, {}, g));
  // Farther than max_distance: that far towards it, turned in proportion.
  GoalSubgoalOptions near;
  near.max_distance = 0.02;
  ASSERT_TRUE(goal_subgoal(s.box, s.moved(0.06, 0.08, 10 * deg), s.planes, {}, near, g));
  EXPECT_NEAR(g.translation_W.norm(), 0.02, 1e-12);
  EXPECT_NEAR(g.translation_W.normalized().dot(Vector3d(0.6, 0.8, 0)), 1.0, 1e-12);
  EXPECT_NEAR(g.planar_rotation, 10 * deg * 0.02 / 0.1, 1e-9);
  // Into the back wall: none.
  EXPECT_FALSE(goal_subgoal(s.box, s.moved(0, 0.5, 0), s.planes, {}, {}, g));
}

TEST(GoalInPrimitiveFrame, PairsThePerceivedAxesWithTheGoalsByTheirDimensions) {
  ObjectPrimitive truth;
  truth.dimensions = Vector3d(0.05, 0.08, 0.12);
  // Perception labels the same box's axes in another order: its x is the true y, y the true z,
  // z the true x (a proper rotation P between the frames).
  Eigen::Matrix3d P;
  P << 0, 0, 1, 1, 0, 0, 0, 1, 0;
  ObjectPrimitive perceived = truth;
  perceived.dimensions = Vector3d(0.08, 0.12, 0.05);
  Eigen::Isometry3d X_Wg = Eigen::Isometry3d::Identity();
  X_Wg.linear() = Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  X_Wg.translation() = Vector3d(0.1, 0.4, 0.2);
  const Eigen::Isometry3d X = goal_in_primitive_frame(perceived, truth.dimensions, X_Wg);
  // The perceived box at the re-expressed goal covers the true box at the goal: same corners.
  std::vector<Vector3d> a = hull_points(perceived, X), b = hull_points(truth, X_Wg);
  const auto less = [](const Vector3d& u, const Vector3d& v) {
    return std::lexicographical_compare(u.data(), u.data() + 3, v.data(), v.data() + 3);
  };
  std::sort(a.begin(), a.end(), less);
  std::sort(b.begin(), b.end(), less);
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_LT((a[i] - b[i]).norm(), 1e-12);
  // And the frame the perceived box would have there satisfies the goal test.
  Eigen::Isometry3d X_perceived = X_Wg;
  X_perceived.linear() = X_Wg.linear() * P;
  EXPECT_TRUE(at_goal(perceived, X_perceived, X, {}));
  // Cylinders keep their frame.
  perceived.type = PrimitiveType::kCylinder;
  EXPECT_TRUE(goal_in_primitive_frame(perceived, truth.dimensions, X_Wg).isApprox(X_Wg));
}

// Two sides 2 mm apart, perceived 1 mm the other way round: pairing by the dimensions turns the
// goal by 90°, tracking the frame through the skill keeps it. The truth is built here: the new
// perception's frame is the tracked one relabelled by a known quarter turn S.
TEST(GoalInTrackedFrame, KeepsTheLabellingThatDimensionsCannotTellApart) {
  ObjectPrimitive truth;
  truth.dimensions = Vector3d(0.070, 0.072, 0.12);
  Eigen::Isometry3d X_Wg = Eigen::Isometry3d::Identity();
  X_Wg.linear() = Eigen::AngleAxisd(0.4, Vector3d::UnitZ()).toRotationMatrix();
  X_Wg.translation() = Vector3d(0.05, 0.4, 0.06);
  // Last round's perception labelled the axes as the truth does; the skill turned the box 30°.
  const Eigen::Matrix3d R_tracked = Eigen::AngleAxisd(0.52, Vector3d::UnitZ()).toRotationMatrix();
  Eigen::Matrix3d S;  // the new labelling: x along the tracked y, y along the tracked −x
  S << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  ObjectPrimitive perceived = truth;
  perceived.X_WO.linear() = R_tracked * S;
  perceived.dimensions = Vector3d(0.0705, 0.0715, 0.12);  // true 0.072, 0.070: swapped by noise
  // The perceived frame at the true goal, and which expression of the goal accepts it.
  Eigen::Isometry3d X_perceived_at_goal = X_Wg;
  X_perceived_at_goal.linear() = X_Wg.linear() * S;
  const Eigen::Isometry3d by_dimensions =
      goal_in_primitive_frame(perceived, truth.dimensions, X_Wg);
  EXPECT_FALSE(at_goal(perceived, X_perceived_at_goal, by_dimensions, {}));
  Eigen::Isometry3d tracked;
  ASSERT_TRUE(goal_in_tracked_frame(perceived, truth.dimensions, R_tracked, X_Wg, tracked));
  EXPECT_TRUE(at_goal(perceived, X_perceived_at_goal, tracked, {}));
  EXPECT_LT((tracked.linear() - X_Wg.linear() * S).cwiseAbs().maxCoeff(), 1e-12);
  // A perceived frame 45° from every tracked axis: the tracking lost it.
  ObjectPrimitive turned = perceived;
  turned.X_WO.linear() =
      Eigen::AngleAxisd(M_PI / 4, Vector3d::UnitZ()).toRotationMatrix() * R_tracked;
  EXPECT_FALSE(goal_in_tracked_frame(turned, truth.dimensions, R_tracked, X_Wg, tracked));
  // Dimensions that tracking pairs 9.6 cm worse in sum than the best pairing: not trusted.
  ObjectPrimitive relabelled = perceived;
  relabelled.X_WO.linear() =
      R_tracked * Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitX()).toRotationMatrix();
  relabelled.dimensions = Vector3d(0.070, 0.072, 0.12);  // y along the tracked z (0.12)
  EXPECT_FALSE(goal_in_tracked_frame(relabelled, truth.dimensions, R_tracked, X_Wg, tracked));
  // Cylinders keep their frame: nothing to carry.
  perceived.type = PrimitiveType::kCylinder;
  EXPECT_FALSE(goal_in_tracked_frame(perceived, truth.dimensions, R_tracked, X_Wg, tracked));
}

// A scene's object in the middle and a goal 4 cm further into the shelf: one push from behind.
Task push_task() {
  SamplerOptions so;
  so.placements = {Placement::kMiddle};
  so.objects = {"cracker_box"};
  Task task;
  EXPECT_TRUE(sample_scene(8, so, task.scene).is_ok());
  const EnvironmentAxes axes = [&] {
    EnvironmentAxes a;
    EXPECT_TRUE(environment_axes(shelf_planes(task.scene.shelf), a).is_ok());
    return a;
  }();
  task.X_WO_goal = task.scene.objects[0].X_WO;
  task.X_WO_goal.translation() += 0.04 * axes.y_W;
  EXPECT_TRUE(check_goal(task).is_ok());
  return task;
}

TEST(TaskLoop, PicksAndPlacesABoxInTheMiddle) {
  // The same box fits the Franka Hand: one pick-and-place to the goal (an extra placement).
  const Task task = push_task();
  TaskRunOptions o;
  o.mode = PlannerMode::kOnlyPickPlace;
  o.max_skills = 3;
  o.report = [](const std::string& line) { std::printf("%s\n", line.c_str()); };
  FeasibleScorer scorer;
  TaskResult r;
  ASSERT_TRUE(run_task(task, o, scorer, nullptr, r).is_ok());
  EXPECT_TRUE(r.success) << r.end << ": " << r.reason << ", " << r.position_error * 1e3 << " mm";
  ASSERT_GE(r.skills.size(), 1u);
  EXPECT_EQ(r.skills[0].type, "pick-place");
  EXPECT_EQ(r.skills[0].outcome, "placed");
}

TEST(TaskLoop, PushesABoxToAGoalBehindItAndLogsEveryRound) {
  const Task task = push_task();
  TaskRunOptions o;
  o.max_skills = 4;
  o.pick_place = false;  // HFVC skills only
  o.report = [](const std::string& line) { std::printf("%s\n", line.c_str()); };
  std::unique_ptr<tools::EngineScorer> model;
  ASSERT_TRUE(tools::EngineScorer::create(tools::default_model_path(), 1, 1, model).is_ok());
  PreconditionScorer& scorer = *model;
  logs::Recorder rec;
  const std::string path = std::string(PIVOT_TEST_LOG_DIR) + "/task_push.mcap";
  ASSERT_TRUE(rec.open(path).is_ok());
  TaskResult r;
  ASSERT_TRUE(run_task(task, o, scorer, &rec, r).is_ok());
  ASSERT_TRUE(rec.close().is_ok());
  EXPECT_TRUE(r.success) << r.end << ": " << r.reason << ", " << r.position_error * 1e3 << " mm";
  EXPECT_EQ(r.end, "goal reached");
  EXPECT_GE(r.skills.size(), 1u);
  EXPECT_LE(r.position_error, 0.015);
  EXPECT_EQ(r.rounds, static_cast<int>(r.skills.size()) + 1);  // the last round sees the goal
}

TEST(TaskLoop, MovesABoxOffTheWallWithHfvcSkillsThenReachesTheGoal) {
  // Sampled task 81: a box against a wall to a goal in the middle. A regression of the whole loop
  // (perception, the shipped model, both skills): an HFVC skill moves it off the wall first (two
  // top pivots). (Task 105 until the model trained on the force rule's executions, 2026-12-25:
  // it still reaches its goal on the suite, in 8 skills, but with this test's draws it ran to the
  // step limit. Until the goal's labelling was tracked from round to round, 2026-12-24, a
  // pick-and-place ended 105; then a side pivot did. Task 137 until perception's noise bands
  // changed its estimate: it then reached the goal with one top pivot.)
  Task task;
  ASSERT_TRUE(sample_task(81, {}, task).is_ok());
  ASSERT_TRUE(task.start_near_wall);
  TaskRunOptions o;
  o.report = [](const std::string& line) { std::printf("%s\n", line.c_str()); };
  std::unique_ptr<tools::EngineScorer> model;
  ASSERT_TRUE(
      tools::EngineScorer::create(tools::default_model_path(), 1, task.scene.seed, model).is_ok());
  TaskResult r;
  ASSERT_TRUE(run_task(task, o, *model, nullptr, r).is_ok());
  EXPECT_TRUE(r.success) << r.end << ": " << r.reason;
  ASSERT_GE(r.skills.size(), 2u);
  EXPECT_NE(r.skills.front().type, "pick-place");
}

// Tasks planned without a model (No-PC: every parameter p = 1, so the test does not hang on the
// shipped weights): a parameter that does not move the object is planned again from the same
// perception, and without the memory of failures the planner chooses it again; with it, no HFVC
// skill repeats the contact point and subgoal of one that left the object where it was. Planned on
// the true object; the first of tasks 12–27 where the premise holds is the case (it moves with any
// change to planning: perceived, task 3, then task 2, then none of 1–16 were it; now task 14).
TEST(TaskLoop, ASkillThatDidNotMoveTheObjectIsNotChosenAgainFromThere) {
  FeasibleScorer feasible;
  const auto repeats = [](const TaskResult& r) {
    int n = 0;
    for (std::size_t i = 0; i < r.skills.size(); ++i)
      for (std::size_t j = 0; j < i; ++j) {
        const TaskSkill &a = r.skills[j], &b = r.skills[i];
        if (!a.no_motion || a.type == "pick-place" || b.type == "pick-place") continue;
        const double turn =
            Eigen::AngleAxisd(a.subgoal_W.linear().transpose() * b.subgoal_W.linear()).angle();
        if ((a.contact_W - b.contact_W).norm() < 0.01 &&
            (a.subgoal_W.translation() - b.subgoal_W.translation()).norm() < 0.01 && turn < 0.17)
          ++n;
      }
    return n;
  };
  bool found = false;
  for (std::uint64_t seed = 12; seed <= 27 && !found; ++seed) {
    Task task;
    ASSERT_TRUE(sample_task(seed, {}, task).is_ok());
    TaskRunOptions o;
    o.planner.seed = task.scene.seed;  // as `pivot run` seeds it
    o.max_skills = 6;
    // What is tested is the memory of failed skills: without the start-balance check, which skips
    // most parameters that would not move the object before any is tried, plans start with ones
    // that do not.
    o.execution.max_start_residual = std::numeric_limits<double>::infinity();
    o.avoid_failed = false;
    o.truth =
        true;  // planned on the true object, so that perception's changes do not move the case
    TaskResult retried, remembered;
    ASSERT_TRUE(run_task(task, o, feasible, nullptr, retried).is_ok());
    if (repeats(retried) == 0) continue;
    found = true;
    std::printf("task %d repeats a failed skill without the memory\n", static_cast<int>(seed));
    o.avoid_failed = true;
    ASSERT_TRUE(run_task(task, o, feasible, nullptr, remembered).is_ok());
    EXPECT_EQ(repeats(remembered), 0) << "task " << seed << " repeats a failed skill "
                                      << repeats(retried) << " times without the memory";
  }
  EXPECT_TRUE(found) << "the premise: without the memory some task repeats a failed skill";
}

// A pick-and-place whose arm path the dry runs find blocked moves nothing: without the memory the
// next round offers the same grasp and placement again (the same perception, the same checks) and
// the loop spends its skills on it; with it that pair is not tried again, the next grasp is, and
// the blocked tries do not count as executed skills.
TEST(TaskLoop, ABlockedPickAndPlaceIsNotTriedAgainAndNotCounted) {
  const auto near = [](const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    return (a.translation() - b.translation()).norm() < 0.01 &&
           Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() < 0.17;
  };
  const auto repeats = [&](const TaskResult& r) {
    int n = 0;
    for (std::size_t i = 0; i < r.skills.size(); ++i)
      for (std::size_t j = 0; j < i; ++j) {
        const TaskSkill &a = r.skills[j], &b = r.skills[i];
        if (a.type == "pick-place" && b.type == "pick-place" && a.before_motion &&
            near(a.grasp_W, b.grasp_W) && near(a.placement_W, b.placement_W))
          ++n;
      }
    return n;
  };
  const auto executed = [](const TaskResult& r) {
    int n = 0;
    for (const TaskSkill& s : r.skills) n += !s.before_motion;
    return n;
  };
  bool found = false;
  for (std::uint64_t seed : {132, 108, 94, 37}) {  // tasks with a blocked path (2026-12-24)
    Task task;
    ASSERT_TRUE(sample_task(seed, {}, task).is_ok());
    TaskRunOptions o;
    o.planner.seed = task.scene.seed;  // as `pivot run` seeds it
    o.max_skills = 4;
    o.avoid_failed = false;
    std::unique_ptr<tools::EngineScorer> model;
    ASSERT_TRUE(tools::EngineScorer::create(tools::default_model_path(), 1, task.scene.seed, model)
                    .is_ok());
    TaskResult retried, remembered;
    ASSERT_TRUE(run_task(task, o, *model, nullptr, retried).is_ok());
    EXPECT_EQ(retried.skills_executed, executed(retried));
    if (repeats(retried) == 0) continue;
    found = true;
    std::printf("task %d repeats a blocked pick-and-place without the memory\n",
                static_cast<int>(seed));
    o.avoid_failed = true;
    ASSERT_TRUE(run_task(task, o, *model, nullptr, remembered).is_ok());
    EXPECT_EQ(repeats(remembered), 0) << "task " << seed;
    EXPECT_EQ(remembered.skills_executed, executed(remembered));
    EXPECT_LE(remembered.skills_executed, o.max_skills);
    break;
  }
  EXPECT_TRUE(found) << "the premise: without the memory some task repeats a blocked one";
}

TEST(TaskLoop, TheSameTaskWritesTheSameLog) {
  Task task;
  ASSERT_TRUE(sample_task(6, {}, task).is_ok());
  TaskRunOptions o;
  o.max_skills = 2;
  std::string bytes[2];
  for (int k = 0; k < 2; ++k) {
    FeasibleScorer scorer;
    logs::Recorder rec;
    const std::string path =
        std::string(PIVOT_TEST_LOG_DIR) + "/task_same_" + std::to_string(k) + ".mcap";
    ASSERT_TRUE(rec.open(path).is_ok());
    TaskResult r;
    ASSERT_TRUE(run_task(task, o, scorer, &rec, r).is_ok());
    ASSERT_TRUE(rec.close().is_ok());
    std::ifstream f(path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    bytes[k] = ss.str();
  }
  EXPECT_GT(bytes[0].size(), 1000u);
  EXPECT_TRUE(bytes[0] == bytes[1]) << "two runs of one task wrote different logs";
}

TEST(TaskLoop, BadGoalsAreErrorsAndImpossibleOnesEndWithAReason) {
  Task task = push_task();
  FeasibleScorer scorer;
  TaskResult r;
  TaskRunOptions o;
  o.max_skills = 1;
  Task outside = task;
  outside.X_WO_goal.translation().z() -= 0.05;
  const logs::Status s = run_task(outside, o, scorer, nullptr, r);
  ASSERT_FALSE(s.is_ok());
  EXPECT_NE(s.message().find("goal: the object at the goal penetrates the shelf"),
            std::string::npos)
      << s.message();
  o.max_skills = 0;
  EXPECT_EQ(run_task(task, o, scorer, nullptr, r).message(), "task: max_skills must be at least 1");
  // A goal turned a quarter turn about the vertical in the same place: no HFVC subgoal turns that
  // far in one step and the depth is 1, so the loop ends within its limit, with its reason.
  Task quarter = task;
  quarter.X_WO_goal = task.scene.objects[0].X_WO;
  quarter.X_WO_goal.linear() = Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitZ()).toRotationMatrix() *
                               quarter.X_WO_goal.linear();
  if (!check_goal(quarter).is_ok()) GTEST_SKIP() << "the turned box does not fit";
  o.max_skills = 2;
  o.planner.max_depth = 1;
  o.pick_place = false;  // a pick-and-place would turn it (placements at any planar rotation)
  ASSERT_TRUE(run_task(quarter, o, scorer, nullptr, r).is_ok());
  EXPECT_FALSE(r.success);
  EXPECT_FALSE(r.end.empty());
  EXPECT_LE(r.skills.size(), 2u);
}

// The in-process scorer's dynamics are the engine's head on the state's points prepared as for
// the probabilities (the same subset and centring), and its probabilities do not change with them;
// a model without the head offers none, and mode dyn refuses it.
TEST(EngineScorer, DynamicsAreTheEnginesHeadOnTheSameInput) {
  inference::ModelConfig c;
  ASSERT_TRUE(inference::config_from_json(
                  R"({"model": "pointnet2_ssg_precondition", "version": "dyn-test",
                      "n_object_points": 64, "n_env_points": 64, "param_dim": 12,
                      "contact_relative": true,
                      "sa1": {"centroids": 16, "radius": 0.08, "neighbours": 8, "mlp": [16, 16]},
                      "sa2": {"centroids": 8, "radius": 0.2, "neighbours": 8, "mlp": [16, 32]},
                      "sa3_mlp": [32, 32], "head": [32, 16], "dynamics_head": true})",
                  &c)
                  .is_ok());
  const std::string dir = std::string(PIVOT_TEST_LOG_DIR);
  ASSERT_TRUE(inference::save_weights(inference::random_weights(c, 5), dir + "/dyn.pvw").is_ok());
  c.dynamics_head = false;
  ASSERT_TRUE(inference::save_weights(inference::random_weights(c, 5), dir + "/nodyn.pvw").is_ok());

  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-0.05f, 0.05f);
  std::vector<float> object_xyz, env_xyz;
  for (int i = 0; i < 300; ++i)
    object_xyz.insert(object_xyz.end(), {0.4f + u(rng), u(rng), 0.05f + u(rng)});
  for (int i = 0; i < 500; ++i)
    env_xyz.insert(env_xyz.end(), {0.4f + 4 * u(rng), 4 * u(rng), 0.0f});
  ObjectPrimitive object;
  object.X_WO.translation() = Eigen::Vector3d(0.4, 0, 0.05);
  const PlanningScene scene{object, {}, object_xyz, env_xyz, centroid_of_points(object_xyz)};
  std::vector<PlannerAction> actions(7);
  for (PlannerAction& a : actions)
    for (float& q : a.q) q = u(rng) * 10;

  std::unique_ptr<tools::EngineScorer> with, again, without;
  ASSERT_TRUE(tools::EngineScorer::create(dir + "/dyn.pvw", 1, 9, with).is_ok());
  ASSERT_TRUE(tools::EngineScorer::create(dir + "/dyn.pvw", 1, 9, again).is_ok());
  ASSERT_TRUE(tools::EngineScorer::create(dir + "/nodyn.pvw", 1, 9, without).is_ok());
  EXPECT_TRUE(with->has_dynamics());
  EXPECT_FALSE(without->has_dynamics());
  std::vector<double> p(actions.size()), p_plain(actions.size());
  std::vector<std::array<double, 3>> d(actions.size());
  ASSERT_TRUE(with->score_dynamics(scene, actions, p, d).is_ok());
  ASSERT_TRUE(again->score(scene, actions, p_plain).is_ok());
  EXPECT_EQ(p, p_plain);

  // The engine itself on the scorer's first call's input (seed 9, call 1).
  std::vector<float> obj, env;
  ASSERT_TRUE(tools::model_scene(scene, 64, 64, 9 * 0x9E3779B97F4A7C15ull + 1, obj, env).is_ok());
  std::shared_ptr<const inference::Model> model;
  ASSERT_TRUE(inference::Model::load(dir + "/dyn.pvw", &model).is_ok());
  std::unique_ptr<inference::Engine> engine;
  ASSERT_TRUE(inference::Engine::create(model, {}, &engine).is_ok());
  ASSERT_TRUE(engine->set_scene(obj.data(), 64, env.data(), 64).is_ok());
  std::vector<float> params, pe(actions.size()), de(3 * actions.size());
  for (const PlannerAction& a : actions) params.insert(params.end(), a.q.begin(), a.q.end());
  ASSERT_TRUE(
      engine->score(params.data(), static_cast<int>(actions.size()), pe.data(), nullptr, de.data())
          .is_ok());
  double spread = 0;
  for (std::size_t i = 0; i < actions.size(); ++i) {
    EXPECT_EQ(p[i], pe[i]) << i;
    for (int k = 0; k < 3; ++k) EXPECT_EQ(d[i][k], de[3 * i + k]) << i << " " << k;
    spread += std::abs(d[i][0] - d[0][0]);
  }
  EXPECT_GT(spread, 0);  // the head depends on the parameter: a test that could fail

  const logs::Status none = without->score_dynamics(scene, actions, p, d);
  EXPECT_NE(none.message().find("no dynamics head"), std::string::npos) << none.message();
  TaskRunOptions o;
  o.mode = PlannerMode::kDyn;
  TaskResult r;
  const logs::Status refused = run_task(push_task(), o, *without, nullptr, r);
  EXPECT_NE(refused.message().find("mode dyn needs a model with the dynamics head"),
            std::string::npos)
      << refused.message();
}

}  // namespace
}  // namespace pivot::sim
