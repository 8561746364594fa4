// The Est-Primitive baseline's scorer: each action simulated on the estimated world
// (estimated_scorer.hpp).
#include "pivot/sim/estimated_scorer.hpp"

#include <algorithm>
#include <cmath>
#include <memory>

#include "pivot/hfvc.hpp"
#include "pivot/sim/skill_robot.hpp"
#include "pivot/skill_parameters.hpp"

namespace pivot::sim {

using Eigen::Vector3d;

Status estimated_world(const ObjectPrimitive& object, std::span<const EnvironmentPlane> planes,
                       double mass, const EstimatedScorerOptions& options, PhysicsModel& out) {
  if (!(mass > 0) || !std::isfinite(mass))
    return Status::error("est-primitive: the object's mass must be positive");
  if (!object.dimensions.allFinite() || !(object.dimensions.minCoeff() > 0) ||
      !object.X_WO.matrix().allFinite())
    return Status::error("est-primitive: a degenerate primitive");
  if (!(options.board_thickness > 0) || !(options.board_margin >= 0))
    return Status::error("est-primitive: board thickness must be positive, margin non-negative");
  out = PhysicsModel(skill_physics_options());
  bool floor = false;
  for (std::size_t i = 0; i < planes.size(); ++i) {
    const EnvironmentPlane& p = planes[i];
    const Vector3d n = p.normal_W, u = p.axis_u_W, v = p.axis_v_W;
    if (!n.allFinite() || !u.allFinite() || !v.allFinite() || !p.centre_W.allFinite() ||
        !p.half_size.allFinite() || std::abs(n.norm() - 1) > 1e-6)
      return Status::error("est-primitive: environment plane " + std::to_string(i) +
                           " is not finite or its normal is not unit");
    // The board's frame: x along u, y along v, z along the normal; its top face on the plane.
    Eigen::Matrix3d R;
    R.col(0) = u.normalized();
    R.col(2) = n;
    R.col(1) = n.cross(R.col(0)).normalized();
    R.col(0) = R.col(1).cross(n);
    Eigen::Isometry3d X_WG = Eigen::Isometry3d::Identity();
    X_WG.linear() = R;
    // The point of the plane nearest the patch's centre, then half a board behind it.
    const Vector3d on_plane = p.centre_W + (p.offset - n.dot(p.centre_W)) * n;
    X_WG.translation() = on_plane - 0.5 * options.board_thickness * n;
    const Vector3d size(2 * p.half_size.x() + 2 * options.board_margin,
                        2 * p.half_size.y() + 2 * options.board_margin, options.board_thickness);
    const bool is_floor = p.role == PlaneRole::kFloor;
    floor = floor || is_floor;
    PIVOT_RETURN_IF_ERROR(
        out.add_static_box("plane " + std::to_string(i), X_WG, size,
                           is_floor ? Material::kShelfBottom : Material::kShelfWall));
  }
  if (!floor) return Status::error("est-primitive: no floor among the environment planes");
  // The primitive, moved out of any board it dips into by less than 5 mm (the estimate's error;
  // the engine would otherwise push it out with a jump).
  ObjectPrimitive o = object;
  for (int pass = 0; pass < 4; ++pass)
    for (const EnvironmentPlane& p : planes) {
      const Vector3d c = o.X_WO.translation();
      const double depth = p.offset + primitive_half_extent(o, p.normal_W) - p.normal_W.dot(c);
      const Vector3d d = c - p.centre_W;
      const bool over = std::abs(d.dot(p.axis_u_W)) <= p.half_size.x() + options.board_margin &&
                        std::abs(d.dot(p.axis_v_W)) <= p.half_size.y() + options.board_margin;
      if (depth > 0 && depth < 0.005 && over) o.X_WO.translation() += (depth + 0.0002) * p.normal_W;
    }
  if (object.type == PrimitiveType::kCylinder)
    return out.add_cylinder("object", 0.5 * o.dimensions.x(), o.dimensions.z(), mass, o.X_WO);
  return out.add_box("object", o.dimensions, mass, o.X_WO);
}

EstimatedPrimitiveScorer::EstimatedPrimitiveScorer(EstimatedScorerOptions options)
    : options_(std::move(options)) {}

Status EstimatedPrimitiveScorer::score(const PlanningScene& scene,
                                       std::span<const PlannerAction> actions,
                                       std::span<double> probabilities) {
  if (actions.size() != probabilities.size())
    return Status::error("est-primitive: one probability per action");
  if (!(options_.time_limit > 0))
    return Status::error("est-primitive: the time limit must be positive");
  PhysicsModel world;
  PIVOT_RETURN_IF_ERROR(
      estimated_world(scene.object, scene.planes, options_.mass, options_, world));
  ExecutionOptions execution = options_.execution;
  execution.time_limit = options_.time_limit;
  HfvcSynthesizer synthesizer(execution.hfvc);
  for (std::size_t i = 0; i < actions.size(); ++i) {
    if (actions[i].kind != ActionKind::kHfvc || !actions[i].scored)
      return Status::error("est-primitive: action " + std::to_string(i) +
                           " is not a scored HFVC action");
    SimSkillRobotOptions ro;
    ro.with_arm = false;  // the planner's actions are already reachable
    std::unique_ptr<SimSkillRobot> robot;
    PIVOT_RETURN_IF_ERROR(SimSkillRobot::create(world, 0, ro, robot));
    robot->set_observed_frame(scene.object.X_WO);
    ExecutionTask task;
    task.object = scene.object;
    task.planes.assign(scene.planes.begin(), scene.planes.end());
    task.parameter = actions[i].hfvc;
    task.mass = options_.mass;
    ExecutionResult r;
    PIVOT_RETURN_IF_ERROR(execute_hfvc(task, *robot, execution, synthesizer, r));
    ++executions_;
    reached_ += r.within_tolerance ? 1 : 0;
    probabilities[i] = r.within_tolerance ? 1.0 : 0.0;
  }
  return Status::ok();
}

}  // namespace pivot::sim
