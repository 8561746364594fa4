// Closed-loop HFVC execution (hfvc_execution.hpp).
#include "pivot/hfvc_execution.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace pivot {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// "0.1 s", not std::to_string's "0.100000 s".
std::string seconds_text(double seconds) {
  char text[32];
  std::snprintf(text, sizeof text, "%g s", seconds);
  return text;
}

using Eigen::Matrix3d;
using Eigen::Vector3d;
using logs::Status;

const char* plane_role_name(PlaneRole role) {
  switch (role) {
    case PlaneRole::kFloor:
      return "floor";
    case PlaneRole::kLeftWall:
      return "left wall";
    case PlaneRole::kRightWall:
      return "right wall";
    case PlaneRole::kBackWall:
      return "back wall";
    case PlaneRole::kMiddleWall:
      return "middle wall";
  }
  return "plane";
}

std::string mm(double metres) {
  return std::to_string(static_cast<int>(std::lround(metres * 1e3)));
}

bool finite_observation(const HandObservation& o) {
  return std::isfinite(o.time) && o.X_WO.matrix().allFinite() && o.p_WH.allFinite() &&
         o.wrench_W.allFinite();
}

Status observe(SkillRobot& robot, HandObservation& o) {
  PIVOT_RETURN_IF_ERROR(robot.observe(o));
  if (!finite_observation(o)) return Status::error("HFVC execution: non-finite observation");
  return Status::ok();
}

HfvcSplit split_for(MotionType motion, const ExecutionOptions& options) {
  switch (motion) {
    case MotionType::kSlide:
      return options.split_slide;
    case MotionType::kPush:
      return options.split_push;
    case MotionType::kPivot:
      return options.split_pivot;
    case MotionType::kTopple:
      return options.split_topple;
  }
  return HfvcSplit::kMaximal;
}

// What became of an executed parameter (ExecutionOutcome), from its result and labels.
ExecutionOutcome classify(const ExecutionTask& task, const ExecutionResult& r) {
  if (r.within_tolerance) return ExecutionOutcome::kSuccess;
  if (r.precondition_satisfied) return ExecutionOutcome::kMostOfTheWay;
  if (r.end == ExecutionEnd::kRejected) return ExecutionOutcome::kRejected;
  if (r.end == ExecutionEnd::kNoContact) return ExecutionOutcome::kNoContact;
  const ObjectPrimitive& o = task.object;
  const PoseComparison moved = compare_object_poses(o, r.X_WO_start, r.X_WO_reached);
  const PoseComparison asked = compare_object_poses(o, r.X_WO_start, task.parameter.subgoal.X_WO);
  if (!r.same_stable_pose) {
    if (asked.same_stable_pose || !moved.same_stable_pose)
      return ExecutionOutcome::kWrongStablePose;
    return ExecutionOutcome::kDidNotTopple;
  }
  if (moved.position_error < 0.005 && moved.rotation_error < 3 * M_PI / 180)
    return ExecutionOutcome::kNoMotion;
  if (r.control_steps > 0 && 3 * r.contact_lost_steps >= r.control_steps)
    return ExecutionOutcome::kLostContact;
  if (r.rotation_error > r.start_rotation_error + 1e-9 && r.rotation_error > 10 * M_PI / 180)
    return ExecutionOutcome::kUnwantedYaw;
  return ExecutionOutcome::kPartial;
}

void finish(const ExecutionTask& task, const Eigen::Isometry3d& X_WO, double time,
            const ExecutionOptions& options, ExecutionResult& result) {
  const Eigen::Isometry3d& X_WG = task.parameter.subgoal.X_WO;
  const PoseComparison c = compare_object_poses(task.object, X_WO, X_WG);
  const PoseComparison start = compare_object_poses(task.object, result.X_WO_start, X_WG);
  result.X_WO_reached = X_WO;
  result.position_error = c.position_error;
  result.rotation_error = c.rotation_error;
  result.add = c.add;
  result.same_stable_pose = c.same_stable_pose;
  result.start_position_error = start.position_error;
  result.start_rotation_error = start.rotation_error;
  result.start_add = start.add;
  result.duration = time;
  const bool executed =
      result.end != ExecutionEnd::kRejected && result.end != ExecutionEnd::kNoContact;
  result.within_tolerance = executed && c.position_error <= options.position_tolerance &&
                            c.rotation_error <= options.rotation_tolerance && c.same_stable_pose;
  result.precondition_satisfied =
      result.within_tolerance ||
      (executed && c.same_stable_pose && c.add <= options.label_remaining * start.add);
  result.outcome = classify(task, result);
}

// The approach: straight along the contact's inward normal until the hand feels the object.
Status approach(const ExecutionTask& task, SkillRobot& robot, const ExecutionOptions& options,
                ExecutionResult& result, HandObservation& o, const ExecutionObserver& observer,
                bool& touched) {
  touched = false;
  const Eigen::Isometry3d& X_WO = task.object.X_WO;
  const Vector3d n_W = X_WO.linear() * task.parameter.contact.n_O;
  const HfvcCommand command = HfvcCommand::velocity(-options.approach_speed * n_W);
  PIVOT_RETURN_IF_ERROR(robot.command(command));
  const double travel = options.standoff + options.approach_overshoot;
  const double t0 = o.time;
  while (o.time - t0 < travel / options.approach_speed) {
    PIVOT_RETURN_IF_ERROR(robot.step());
    PIVOT_RETURN_IF_ERROR(observe(robot, o));
    if (observer) {
      ExecutionStep step;
      step.approach = true;
      step.observation = &o;
      step.command = &command;
      observer(step);
    }
    if (o.wrench_W.head<3>().norm() > options.contact_force) {
      touched = true;
      break;
    }
  }
  result.approach_duration = o.time - t0;
  if (!touched) {
    result.end = ExecutionEnd::kNoContact;
    result.reason = "no contact: the hand passed the expected contact by " +
                    mm(options.approach_overshoot) + " mm without feeling the object";
    return Status::ok();
  }
  // The contact point: the fingertip's surface towards the object, moving with the object.
  const Vector3d p_W_touch = o.p_WH - robot.hand_radius() * n_W;
  result.p_OH = o.X_WO.inverse() * p_W_touch;
  return Status::ok();
}

// A point on the free side of a divider's opposite face is beyond this face, not in it.
bool beyond_divider(const EnvironmentPlane& face, std::span<const EnvironmentPlane> planes,
                    const Vector3d& p_W) {
  for (const EnvironmentPlane& other : planes)
    if (other.role == PlaneRole::kMiddleWall && other.normal_W.dot(face.normal_W) < -0.9 &&
        other.normal_W.dot(p_W) - other.offset > 0)
      return true;
  return false;
}

// Why a fingertip centred at `p` and pressing along `d` does not fit (empty when it does): clear
// of every plane it hangs over by `clearance`. Its extent towards a plane: its thickness along d,
// the patch's half side across it (the robot holds one patch edge level, SkillRobot::place_hand).
std::string fingertip_room(std::span<const EnvironmentPlane> planes, const Vector3d& p,
                           const Vector3d& d, double r, double patch, double clearance) {
  for (const EnvironmentPlane& plane : planes) {
    if (plane.role == PlaneRole::kMiddleWall && beyond_divider(plane, planes, p)) continue;
    const Vector3d q = p - plane.centre_W;
    if (std::abs(q.dot(plane.axis_u_W)) > plane.half_size.x() + r + patch ||
        std::abs(q.dot(plane.axis_v_W)) > plane.half_size.y() + r + patch)
      continue;
    const double c = std::abs(plane.normal_W.dot(d));
    const double needed = r * c + patch * std::sqrt(std::max(0.0, 1 - c * c)) + clearance;
    const double distance = plane.normal_W.dot(p) - plane.offset;
    if (distance < needed)
      return mm(distance) + " mm from the " + plane_role_name(plane.role) + " (needs " +
             mm(needed) + " mm)";
  }
  return {};
}

}  // namespace

std::string approach_obstruction(const ObjectPrimitive& object,
                                 std::span<const EnvironmentPlane> planes,
                                 const HfvcParameter& parameter, double r, double patch,
                                 const ExecutionOptions& options) {
  const Vector3d d = -(object.X_WO.linear() * parameter.contact.n_O);  // approach direction
  const Vector3d p_start = object.X_WO * parameter.contact.p_OC - d * (r + options.standoff);
  if (std::string room = fingertip_room(planes, p_start, d, r, patch, options.clearance);
      !room.empty())
    return "no room for the fingertip: the approach starts " + room;
  // At the subgoal the fingertip still presses on the contact, which moved with the object: its
  // thickness must fit there (not its patch's side, which slides on the face as the object turns:
  // topples that end with the contact near the floor succeed).
  if (options.end_clearance > -kInfinity) {
    const Eigen::Isometry3d& X_WG = parameter.subgoal.X_WO;
    const Vector3d d_end = -(X_WG.linear() * parameter.contact.n_O);
    const Vector3d p_end = X_WG * parameter.contact.p_OC - d_end * r;
    if (std::string room = fingertip_room(planes, p_end, d_end, r, 0.0, options.end_clearance);
        !room.empty())
      return "no room for the fingertip at the subgoal: it would be " + room;
  }
  if (std::string pull = pull_obstruction(object, parameter, options); !pull.empty()) return pull;
  if (std::string topple = topple_obstruction(object, planes, parameter, patch, options);
      !topple.empty())
    return topple;
  return translation_obstruction(object, planes, parameter, options);
}

namespace {

const EnvironmentPlane* floor_of(std::span<const EnvironmentPlane> planes) {
  for (const EnvironmentPlane& plane : planes)
    if (plane.role == PlaneRole::kFloor) return &plane;
  return nullptr;
}

// Whether a support point of the object lies within `reach` of the plane, over its patch.
bool within_reach(const ObjectPrimitive& object, const EnvironmentPlane& plane, double reach) {
  for (const Vector3d& p_O : primitive_support_points(object)) {
    const Vector3d p_W = object.X_WO * p_O;
    const Vector3d q = p_W - plane.centre_W;
    if (std::abs(plane.normal_W.dot(p_W) - plane.offset) <= reach &&
        std::abs(q.dot(plane.axis_u_W)) <= plane.half_size.x() + reach &&
        std::abs(q.dot(plane.axis_v_W)) <= plane.half_size.y() + reach)
      return true;
  }
  return false;
}

// The fixed axis of the motion from X_WO to X_WG (a point on it and the turn, axis × angle);
// false for a translation.
bool screw_axis(const Eigen::Isometry3d& X_WO, const Eigen::Isometry3d& X_WG, Vector3d& c,
                Vector3d& a, double& theta) {
  const Eigen::Isometry3d T = X_WG * X_WO.inverse();
  const Eigen::AngleAxisd turn(T.linear());
  if (std::abs(turn.angle()) < 1e-6) return false;
  a = turn.axis();
  theta = turn.angle();
  const Vector3d t = T.translation();
  const Vector3d t_across = t - a * a.dot(t);
  // (I − R) c = t_across, solved in the plane across a.
  c = 0.5 * (t_across + a.cross(t_across) / std::tan(0.5 * theta));
  return true;
}

// cos 30°: a wall whose normal is this close to the topple's axis is across it.
constexpr double kAcrossAxis = 0.866;

}  // namespace

std::string topple_obstruction(const ObjectPrimitive& object,
                               std::span<const EnvironmentPlane> planes,
                               const HfvcParameter& parameter, double hand_patch_half_size,
                               const ExecutionOptions& options) {
  if (!(options.topple_friction_slack > 0) || parameter.motion != MotionType::kTopple ||
      parameter.subgoal.against_wall)
    return {};
  const Eigen::Isometry3d& X_WO = object.X_WO;
  const EnvironmentPlane* floor = floor_of(planes);
  if (floor == nullptr) return {};
  Vector3d c, a;
  double theta = 0;
  if (!screw_axis(X_WO, parameter.subgoal.X_WO, c, a, theta)) return {};
  if (theta < 0) {
    a = -a;
    theta = -theta;
  }
  const Vector3d z = floor->normal_W;
  if (object.type == PrimitiveType::kCylinder) {
    // A cylinder's subgoal frame is fixed only up to a turn about its axis, and the screw axis
    // between the two frames takes that turn in: it is not the line the can tips about. That is
    // the rim's point furthest along the way the centre moves, on the floor (standing: the bottom
    // rim; lying: the lowest point of the end it moves towards), with the axis across the move.
    Vector3d d = parameter.subgoal.X_WO.translation() - X_WO.translation();
    d -= z * z.dot(d);
    if (d.norm() < 1e-6) return {};
    d.normalize();
    const Vector3d axis = X_WO.linear().col(2);
    const double r = 0.5 * object.dimensions.x(), h = 0.5 * object.dimensions.z();
    if (std::abs(axis.dot(z)) >= M_SQRT1_2) {
      c = X_WO.translation() - h * (axis.dot(z) >= 0 ? axis : Vector3d(-axis)) + r * d;
    } else {
      c = X_WO.translation() + h * (axis.dot(d) >= 0 ? axis : Vector3d(-axis)) - r * z;
    }
    a = z.cross(d);
  }
  // A wall along the axis cannot hold the edge: the box tips away from it (its contact
  // separates) or into it (blocked). One across the axis that a box touches or nearly does, which
  // the tipping box slides along, is not judged: its friction and its hold on the box's yaw are
  // not modelled here, and such topples do succeed. A can touches such a wall at one point of its
  // rim, which holds neither: it is judged as in the open.
  for (const EnvironmentPlane& plane : planes)
    if (object.type == PrimitiveType::kCuboid && plane.role != PlaneRole::kFloor &&
        std::abs(plane.normal_W.dot(a)) > kAcrossAxis &&
        within_reach(object, plane, options.topple_wall_reach))
      return {};
  const double mu_hand = options.hand_friction * options.topple_friction_slack;
  const double mu_floor = options.modes.floor_friction * options.topple_friction_slack;
  // Per unit weight: gravity's tipping moment about the edge (negative while the centre is
  // behind it), and per unit hand force along f̂ its tipping moment.
  const double gravity = (X_WO.translation() - c).cross(-z).dot(a);
  const Vector3d n = X_WO.linear() * parameter.contact.n_O;
  const Vector3d u = n.unitOrthogonal(), w = n.cross(u);
  // A patch presses anywhere over its square (its centre of pressure): its corners bound the
  // moment arms, held with one edge level (SkillRobot::place_hand).
  const Vector3d level = z.cross(n).norm() > 1e-6 ? Vector3d(z.cross(n).normalized()) : u;
  const Vector3d across = n.cross(level);
  std::vector<Vector3d> points;
  for (int i = -1; i <= 1; ++i)
    for (int j = -1; j <= 1; ++j)
      points.push_back(X_WO * parameter.contact.p_OC +
                       hand_patch_half_size * (i * level + j * across));
  constexpr int kAround = 72, kOut = 8;
  for (int i = 0; i <= kOut; ++i) {
    const double rho = mu_hand * i / kOut;
    for (int j = 0; j < (i == 0 ? 1 : kAround); ++j) {
      const double phi = 2 * M_PI * j / kAround;
      const Vector3d f = -n + rho * (std::cos(phi) * u + std::sin(phi) * w);
      // The floor's reaction mg·z − N·f inside its cone: N·(|f across z| + μ f·z) ≤ μ.
      const double load = (f - z * z.dot(f)).norm() + mu_floor * z.dot(f);
      const double most = load > 0 ? mu_floor / load : kInfinity;
      for (const Vector3d& p : points) {
        // N ≥ −gravity / moment tips it.
        const double moment = (p - c).cross(f).dot(a);
        if (moment > 0 && std::max(0.0, -gravity / moment) <= most) return {};
      }
    }
  }
  return "the topple cannot start: no push in the fingertip's friction cone tips the object about "
         "its edge before the edge slides on the floor";
}

namespace {

// max over v in the disc |v| ≤ r of v·g subject to v·q = b, for 2-vectors; -inf when
// infeasible. Used by translation_obstruction.
double disc_max(const Eigen::Vector2d& g, const Eigen::Vector2d& q, double b, double r) {
  if (q.norm() < 1e-12) return std::abs(b) < 1e-12 ? r * g.norm() : -kInfinity;
  const double d = b / q.norm();
  if (std::abs(d) > r) return -kInfinity;
  const Eigen::Vector2d p0 = q.normalized() * d;
  const Eigen::Vector2d e(-q.normalized().y(), q.normalized().x());
  return p0.dot(g) + std::abs(e.dot(g)) * std::sqrt(r * r - d * d);
}

// max over the disc |v| ≤ r of v·g subject to v·q ≤ b: the unconstrained optimum if it satisfies
// it, else the best on the line v·q = b.
double disc_max_half(const Eigen::Vector2d& g, const Eigen::Vector2d& q, double b, double r) {
  const Eigen::Vector2d v = g.norm() > 1e-12 ? Eigen::Vector2d(g.normalized() * r)
                                             : Eigen::Vector2d::Zero();
  if (v.dot(q) <= b) return v.dot(g);
  return disc_max(g, q, b, r);
}

}  // namespace

std::string translation_obstruction(const ObjectPrimitive& object,
                                    std::span<const EnvironmentPlane> planes,
                                    const HfvcParameter& parameter,
                                    const ExecutionOptions& options) {
  if (!(options.slide_friction_slack > 0)) return {};
  const Eigen::Isometry3d& X_WO = object.X_WO;
  Vector3d c, a;
  double theta = 0;
  if (screw_axis(X_WO, parameter.subgoal.X_WO, c, a, theta)) return {};
  const EnvironmentPlane* floor = floor_of(planes);
  if (floor == nullptr) return {};
  const Vector3d z = floor->normal_W;
  // A lying cylinder rolls rather than slides: the floor's friction does not oppose it.
  if (object.type == PrimitiveType::kCylinder && std::abs(X_WO.linear().col(2).dot(z)) < M_SQRT1_2)
    return {};
  Vector3d t = parameter.subgoal.X_WO.translation() - X_WO.translation();
  t -= z * z.dot(t);
  if (t.norm() < 1e-6) return {};
  t.normalize();
  const Vector3d s = z.cross(t);
  const double k = options.slide_friction_slack;
  const double mu_hand = options.hand_friction * k, mu_floor = options.modes.floor_friction * k;
  const double mu_wall = options.modes.wall_friction * k;
  // Walls the object slides along, by side: +1 where the wall's normal is along s (the object
  // may press on it towards −s), −1 along −s.
  bool wall_side[2] = {false, false};
  for (const EnvironmentPlane& plane : planes)
    if (plane.role != PlaneRole::kFloor && std::abs(plane.normal_W.dot(t)) <= 0.3 &&
        within_reach(object, plane, options.slide_wall_reach))
      wall_side[plane.normal_W.dot(s) > 0 ? 0 : 1] = true;
  if (wall_side[0] && wall_side[1]) return {};  // held on both sides: any sideways force
  // f = −n + v, v = α u + β w in the cone's disc. Along t̂ the drive per unit N is
  // f·(t + μ_f z) (the floor's friction falls as the hand lifts), less μ_w|f·s| against a wall;
  // across, f·s must vanish, or push into the wall.
  const Vector3d n = X_WO.linear() * parameter.contact.n_O;
  const Vector3d u = n.unitOrthogonal(), w = n.cross(u);
  const Vector3d g3 = t + mu_floor * z;
  const Eigen::Vector2d g(u.dot(g3), w.dot(g3)), q(u.dot(s), w.dot(s));
  double best = -n.dot(g3) + disc_max(g, q, n.dot(s), mu_hand);
  for (int side = 0; side < 2; ++side) {
    if (!wall_side[side]) continue;
    // The wall's normal along σ·s (σ = +1 for side 0): the hand may push towards −σ·s, f·s·σ ≤ 0,
    // and the wall's friction costs μ_w|f·s| = −σ μ_w f·s.
    const double sigma = side == 0 ? 1.0 : -1.0;
    const Vector3d g_wall = g3 + sigma * mu_wall * s;
    const Eigen::Vector2d gw(u.dot(g_wall), w.dot(g_wall));
    best = std::max(best, -n.dot(g_wall) +
                              disc_max_half(gw, sigma * q, sigma * n.dot(s), mu_hand));
  }
  if (best > 1e-9) return {};
  return "the slide cannot start: no push in the fingertip's friction cone moves the object "
         "along the translation without also pushing it across";
}

std::string pull_obstruction(const ObjectPrimitive& object, const HfvcParameter& parameter,
                             const ExecutionOptions& options) {
  if (!(options.pull_margin >= 0)) return {};
  const Eigen::Isometry3d& X_WO = object.X_WO;
  const Eigen::Isometry3d T = parameter.subgoal.X_WO * X_WO.inverse();  // in W
  const Vector3d p = X_WO * parameter.contact.p_OC;
  const Vector3d n = X_WO.linear() * parameter.contact.n_O;
  Vector3d c, a, v = T.translation();
  double theta = 0;
  if (screw_axis(X_WO, parameter.subgoal.X_WO, c, a, theta))
    v = theta * a.cross(p - c) + a * a.dot(T.translation());
  if (!(v.norm() > 1e-9)) return {};
  const double angle = std::acos(std::clamp(v.normalized().dot(n), -1.0, 1.0));
  const double least = 0.5 * M_PI - std::atan(std::max(0.0, options.hand_friction));
  if (angle >= least - options.pull_margin) return {};
  char text[160];
  std::snprintf(text, sizeof text,
                "the hand would have to pull: the motion moves the contact point %.0f° from its "
                "outward normal (pushing needs more than %.0f°)",
                angle * 180 / M_PI, least * 180 / M_PI);
  return text;
}

const char* execution_outcome_name(ExecutionOutcome outcome) {
  switch (outcome) {
    case ExecutionOutcome::kSuccess:
      return "success";
    case ExecutionOutcome::kMostOfTheWay:
      return "most of the way";
    case ExecutionOutcome::kRejected:
      return "rejected";
    case ExecutionOutcome::kNoContact:
      return "no contact";
    case ExecutionOutcome::kWrongStablePose:
      return "wrong stable pose";
    case ExecutionOutcome::kDidNotTopple:
      return "did not topple";
    case ExecutionOutcome::kNoMotion:
      return "no motion";
    case ExecutionOutcome::kLostContact:
      return "lost contact";
    case ExecutionOutcome::kUnwantedYaw:
      return "unwanted yaw";
    case ExecutionOutcome::kPartial:
      return "partial";
  }
  return "?";
}

const char* execution_end_name(ExecutionEnd end) {
  switch (end) {
    case ExecutionEnd::kStalled:
      return "stalled";
    case ExecutionEnd::kTimeLimit:
      return "time limit";
    case ExecutionEnd::kRejected:
      return "rejected";
    case ExecutionEnd::kNoContact:
      return "no contact";
    case ExecutionEnd::kSynthesisFailed:
      return "synthesis failed";
  }
  return "?";
}

PoseComparison compare_object_poses(const ObjectPrimitive& object, const Eigen::Isometry3d& X_WA,
                                    const Eigen::Isometry3d& X_WB) {
  PoseComparison c;
  c.position_error = (X_WA.translation() - X_WB.translation()).norm();
  const Matrix3d R_AB = X_WA.linear().transpose() * X_WB.linear();
  if (object.type == PrimitiveType::kCuboid) {
    // The box's proper symmetries: identity and the half turns about its axes.
    double best = M_PI;
    for (const Vector3d& s :
         {Vector3d(1, 1, 1), Vector3d(1, -1, -1), Vector3d(-1, 1, -1), Vector3d(-1, -1, 1)}) {
      const Eigen::AngleAxisd aa(R_AB * s.asDiagonal().toDenseMatrix());
      best = std::min(best, std::abs(aa.angle()));
    }
    c.rotation_error = best;
  } else {
    const double cosine =
        std::clamp(std::abs(X_WA.linear().col(2).dot(X_WB.linear().col(2))), 0.0, 1.0);
    c.rotation_error = std::acos(cosine);
  }
  // ADD over the same symmetries (a box turned half a turn about an axis is the same box; a
  // cylinder turned about its axis, or end over end, is the same cylinder): the least mean
  // distance of the support points over the symmetries applied to B, so that it agrees with
  // the rotation error. Cylinders: the turn about the axis in 1° steps.
  const std::vector<Vector3d> points = primitive_support_points(object);
  const auto add_with = [&](const Matrix3d& S) {
    double sum = 0.0;
    for (const Vector3d& p : points) sum += (X_WA * p - X_WB * (S * p)).norm();
    return sum / static_cast<double>(points.size());
  };
  c.add = std::numeric_limits<double>::infinity();
  if (object.type == PrimitiveType::kCuboid) {
    for (const Vector3d& s :
         {Vector3d(1, 1, 1), Vector3d(1, -1, -1), Vector3d(-1, 1, -1), Vector3d(-1, -1, 1)})
      c.add = std::min(c.add, add_with(s.asDiagonal().toDenseMatrix()));
  } else {
    const Matrix3d flip = Vector3d(1, -1, -1).asDiagonal().toDenseMatrix();
    for (int degree = 0; degree < 360; ++degree) {
      const Matrix3d turn =
          Eigen::AngleAxisd(degree * M_PI / 180, Vector3d::UnitZ()).toRotationMatrix();
      c.add = std::min({c.add, add_with(turn), add_with(flip * turn)});
    }
  }
  // Stable pose: the axis that points up (either way) for a cuboid; standing or lying else.
  const int a = stable_pose(object, X_WA), b = stable_pose(object, X_WB);
  c.same_stable_pose = object.type == PrimitiveType::kCuboid ? a / 2 == b / 2 : a == b;
  return c;
}

std::array<double, 3> planar_delta_over_symmetries(const ObjectPrimitive& object,
                                                   const Eigen::Isometry3d& X_WA,
                                                   const Eigen::Isometry3d& X_WB) {
  const Vector3d d = X_WB.translation() - X_WA.translation();
  const Matrix3d& R_A = X_WA.linear();
  if (object.type == PrimitiveType::kCylinder) {
    // Lying in both: the turn between the axes' horizontal directions, either way round (within
    // ±90°). Standing in either: a turn about its own axis is no motion, and tilts have no yaw.
    const Vector3d z = Vector3d::UnitZ();
    const Vector3d a = R_A.col(2), b = X_WB.linear().col(2);
    const Vector3d ha = a - a.dot(z) * z, hb = b - b.dot(z) * z;
    double yaw = 0.0;
    if (ha.norm() > 0.5 && hb.norm() > 0.5) {
      yaw = std::atan2(ha.cross(hb).dot(z), ha.dot(hb));
      if (yaw > M_PI / 2) yaw -= M_PI;
      if (yaw <= -M_PI / 2) yaw += M_PI;
    }
    return {d.x(), d.y(), yaw};
  }
  // The symmetric equivalent R_B·S nearest R_A, then the yaw of R_B·S·R_Aᵀ.
  Matrix3d best = X_WB.linear();
  double least = 4.0;
  for (const Vector3d& s :
       {Vector3d(1, 1, 1), Vector3d(1, -1, -1), Vector3d(-1, 1, -1), Vector3d(-1, -1, 1)}) {
    const Matrix3d R = X_WB.linear() * s.asDiagonal().toDenseMatrix();
    const double angle = std::abs(Eigen::AngleAxisd(R * R_A.transpose()).angle());
    if (angle < least) least = angle, best = R;
  }
  const Matrix3d R = best * R_A.transpose();
  return {d.x(), d.y(), std::atan2(R(1, 0), R(0, 0))};
}

namespace {

// The synthesizer's task for a skill: its contacts (found at the contact, or at the estimate for
// the first-step check), the hand's contact point in O, the split and the normal-force floor for
// the parameter's motion.
HfvcTask skill_task(const ExecutionTask& task, const std::vector<EnvironmentContact>& contacts,
                    const Vector3d& p_OH, double hand_patch_half_size,
                    const ExecutionOptions& options) {
  const HfvcParameter& parameter = task.parameter;
  HfvcTask hfvc_task;
  hfvc_task.object = task.object;
  hfvc_task.mass = task.mass;
  hfvc_task.contacts = contacts;
  hfvc_task.p_OH = p_OH;
  hfvc_task.n_OH = -parameter.contact.n_O;
  hfvc_task.X_WG = parameter.subgoal.X_WO;
  hfvc_task.hand_patch_half_size = hand_patch_half_size;
  if (options.update_contacts) hfvc_task.planes = task.planes;
  hfvc_task.modes = options.modes;
  hfvc_task.split = split_for(parameter.motion, options);
  if (parameter.motion == MotionType::kTopple && parameter.side != ContactSide::kTop &&
      task.object.type == PrimitiveType::kCuboid)
    hfvc_task.hand_normal_force_per_weight = options.side_topple_normal_force_per_weight;
  return hfvc_task;
}

}  // namespace

std::string start_balance_obstruction(const ObjectPrimitive& object, double mass,
                                      std::span<const EnvironmentPlane> planes,
                                      const HfvcParameter& parameter, double hand_patch_half_size,
                                      const ExecutionOptions& options,
                                      HfvcSynthesizer& synthesizer, double* residual) {
  if (residual != nullptr) *residual = std::numeric_limits<double>::quiet_NaN();
  if (!(options.max_start_residual < kInfinity)) return {};
  ExecutionTask task;
  task.object = object;
  task.planes.assign(planes.begin(), planes.end());
  task.parameter = parameter;
  task.mass = mass;
  std::vector<EnvironmentContact> contacts;
  if (!find_environment_contacts(object, object.X_WO, parameter.subgoal.X_WO, planes, options.modes,
                                 contacts)
           .is_ok())
    return {};
  HfvcTask first = skill_task(task, contacts, parameter.contact.p_OC, hand_patch_half_size, options);
  first.hand_normal_force_per_weight = -1.0;  // whether any force balances, not how hard
  if (!synthesizer.set_task(first).is_ok()) return {};
  HfvcCommand command;
  HfvcStepReport report;
  const Status step = synthesizer.synthesize(object.X_WO, command, report);
  if (!step.is_ok() && !report.force_infeasible) return {};
  if (residual != nullptr) *residual = report.balance_residual;
  if (!(report.balance_residual > options.max_start_residual)) return {};
  char share[48];
  std::snprintf(share, sizeof share, "%.0f %% of its weight", 100 * report.balance_residual);
  return std::string("no contact forces move the object as asked from its start: the first "
                     "step's force QP leaves ") +
         share + " unbalanced";
}

Status execute_hfvc(const ExecutionTask& task, SkillRobot& robot, const ExecutionOptions& options,
                    HfvcSynthesizer& synthesizer, ExecutionResult& result,
                    const ExecutionObserver& observer) {
  result = ExecutionResult{};
  const HfvcParameter& parameter = task.parameter;
  if (!task.object.X_WO.matrix().allFinite() || !parameter.subgoal.X_WO.matrix().allFinite() ||
      !parameter.contact.p_OC.allFinite() || !parameter.contact.n_O.allFinite())
    return Status::error("HFVC execution: non-finite object pose, subgoal or contact point");
  if (task.planes.empty()) return Status::error("HFVC execution: no environment planes");
  HandObservation o;
  PIVOT_RETURN_IF_ERROR(observe(robot, o));
  const double t_start = o.time;
  result.X_WO_start = o.X_WO;
  result.X_WO_reached = o.X_WO;

  // Where the approach starts; a face against the floor or a wall leaves no room there.
  const Eigen::Isometry3d& X_WO = task.object.X_WO;
  const Vector3d n_W = X_WO.linear() * parameter.contact.n_O;
  const double r = robot.hand_radius();
  const Vector3d p_start = X_WO * parameter.contact.p_OC + n_W * (r + options.standoff);
  result.reason = approach_obstruction(task.object, task.planes, parameter, r,
                                       robot.hand_patch_half_size(), options);
  if (!result.reason.empty()) {
    result.end = ExecutionEnd::kRejected;
    finish(task, o.X_WO, 0.0, options, result);
    return Status::ok();
  }
  // The first control step at the estimate, before anything moves: when no contact forces can
  // balance the object under the motion asked, the parameter is not tried.
  result.reason = start_balance_obstruction(task.object, task.mass, task.planes, parameter,
                                            robot.hand_patch_half_size(), options, synthesizer,
                                            &result.start_residual);
  if (!result.reason.empty()) {
    result.end = ExecutionEnd::kRejected;
    finish(task, o.X_WO, 0.0, options, result);
    return Status::ok();
  }
  if (const Status placed = robot.place_hand(p_start, -n_W); !placed.is_ok()) {
    result.end = ExecutionEnd::kRejected;
    result.reason = "the hand cannot reach the approach start: " + placed.message();
    finish(task, o.X_WO, 0.0, options, result);
    return Status::ok();
  }
  PIVOT_RETURN_IF_ERROR(observe(robot, o));

  bool touched = false;
  PIVOT_RETURN_IF_ERROR(approach(task, robot, options, result, o, observer, touched));
  if (!touched) {
    finish(task, o.X_WO, o.time - t_start, options, result);
    return Status::ok();
  }

  // The contact mode, fixed for the skill, from the pose at contact and the subgoal.
  PIVOT_RETURN_IF_ERROR(find_environment_contacts(task.object, o.X_WO, parameter.subgoal.X_WO,
                                                  task.planes, options.modes, result.contacts));
  PIVOT_RETURN_IF_ERROR(synthesizer.set_task(
      skill_task(task, result.contacts, result.p_OH, robot.hand_patch_half_size(), options)));

  // The loop: synthesise, command, step, until the errors stop improving.
  const double t_hfvc = o.time;
  double best_position = std::numeric_limits<double>::infinity(), best_rotation = best_position;
  double best_force = 0.0;
  double last_improvement = o.time;
  int failures_in_a_row = 0;
  HfvcCommand command;
  HfvcStepReport report;
  result.end = ExecutionEnd::kTimeLimit;
  while (o.time - t_hfvc < options.time_limit) {
    const Status synthesis = synthesizer.synthesize(o.X_WO, command, report);
    // Only steps without a command (an infeasible force step commands the least-violating
    // force) end the skill when they run on.
    if (synthesis.is_ok() || report.force_infeasible) {
      failures_in_a_row = 0;
    } else if (++failures_in_a_row > options.max_synthesis_failures) {
      result.end = ExecutionEnd::kSynthesisFailed;
      result.reason = "synthesis failed " + std::to_string(failures_in_a_row) +
                      " steps in a row: " + synthesis.message();
      break;
    }
    if (observer) {
      ExecutionStep step;
      step.observation = &o;
      step.command = &command;
      step.report = &report;
      step.synthesis = &synthesis;
      observer(step);
    }
    // The termination rule (B.3): neither error has improved (by more than the noise floor)
    // on its value at the last improvement for stall_time, nor has the hand's force grown.
    if (report.position_error < best_position - options.position_improvement) {
      best_position = report.position_error;
      last_improvement = o.time;
    }
    if (report.rotation_error < best_rotation - options.rotation_improvement) {
      best_rotation = report.rotation_error;
      last_improvement = o.time;
    }
    if (const double force = o.wrench_W.head<3>().norm();
        options.force_improvement > 0 && force > best_force + options.force_improvement) {
      best_force = force;
      last_improvement = o.time;
    }
    if (o.time - t_hfvc < options.termination_grace) last_improvement = o.time;
    if (o.time - last_improvement > options.stall_time + 1e-9) {
      result.end = ExecutionEnd::kStalled;
      result.reason = options.force_improvement > 0
                          ? "neither error improved nor the hand's force grew for " +
                                seconds_text(options.stall_time)
                          : "neither error improved for " + seconds_text(options.stall_time);
      break;
    }
    // The step is executed: its synthesis counts (the one that ended the loop does not).
    ++result.control_steps;
    result.force_controlled_steps += report.n_force > 0 ? 1 : 0;
    if (o.wrench_W.head<3>().norm() < options.contact_force) ++result.contact_lost_steps;
    if (!synthesis.is_ok()) ++result.synthesis_failures;
    if (report.force_infeasible) ++result.infeasible_force_steps;
    PIVOT_RETURN_IF_ERROR(robot.command(command));
    PIVOT_RETURN_IF_ERROR(robot.step());
    PIVOT_RETURN_IF_ERROR(observe(robot, o));
  }
  if (result.end == ExecutionEnd::kTimeLimit)
    result.reason = "time limit of " + seconds_text(options.time_limit);
  finish(task, o.X_WO, o.time - t_start, options, result);
  return Status::ok();
}

}  // namespace pivot
