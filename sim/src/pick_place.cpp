// Executing a pick-and-place parameter in the contact engine with two finger pads (pick_place.hpp).
#include "pivot/sim/pick_place.hpp"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>
#include <vector>

#include "pick_place_arm.hpp"
#include "pivot/hfvc_execution.hpp"

namespace pivot::sim {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

Isometry3d interpolate(const Isometry3d& A, const Isometry3d& B, double s) {
  Isometry3d X = Isometry3d::Identity();
  X.translation() = (1 - s) * A.translation() + s * B.translation();
  X.linear() = Eigen::Quaterniond(A.linear())
                   .slerp(s, Eigen::Quaterniond(B.linear()))
                   .normalized()
                   .toRotationMatrix();
  return X;
}

double rotation_angle(const Isometry3d& A, const Isometry3d& B) {
  return Eigen::AngleAxisd(A.linear().transpose() * B.linear()).angle();
}

Status check_options(const PickPlaceExecOptions& o) {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0; };
  const auto non_negative = [](double x) { return std::isfinite(x) && x >= 0; };
  if (!positive(o.grip_force)) return Status::error("pick-place: grip_force must be positive");
  if (!positive(o.max_opening) || !non_negative(o.finger_clearance))
    return Status::error("pick-place: max_opening must be positive, finger_clearance >= 0");
  if (!non_negative(o.approach_distance) || !non_negative(o.lift_height))
    return Status::error("pick-place: approach_distance and lift_height must be non-negative");
  if (!positive(o.speed) || !positive(o.angular_speed))
    return Status::error("pick-place: speed and angular_speed must be positive");
  if (!positive(o.close_time) || !non_negative(o.hold_time) || !non_negative(o.settle_time))
    return Status::error("pick-place: close_time must be positive, hold and settle times >= 0");
  if (!positive(o.slip_distance) || !positive(o.position_tolerance) ||
      !positive(o.rotation_tolerance))
    return Status::error("pick-place: slip_distance and the tolerances must be positive");
  if (o.collision_check_every < 1 || !non_negative(o.arm_clearance))
    return Status::error("pick-place: collision_check_every must be >= 1, arm_clearance >= 0");
  if (o.arm_start_attempts < 1 || o.arm_start_attempts > 1000)
    return Status::error("pick-place: arm_start_attempts must be in 1..1000");
  return check_physics_options(o.physics);
}

std::string vec(const Vector3d& p) {
  std::ostringstream s;
  s.precision(3);
  s << "(" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  return s.str();
}

// The arm following the hand's reference pose by IK from its last configuration (restarts where
// tracking fails), its shapes checked against the shelf every few steps. Deterministic: the same
// start and poses give the same configurations, so a dry run predicts the execution's arm.
class ArmFollower {
 public:
  ArmFollower(internal::ArmWorld& arm, int check_every) : arm_(arm), check_every_(check_every) {}

  void start(const Eigen::VectorXd& q) { q_ = q, tracking_ = true, steps_ = 0; }

  // Returns "" or the end ("unreachable", "collision"), with reason().
  std::string follow(const Isometry3d& X_WG) {
    Eigen::VectorXd q;
    if (!internal::reach(arm_, X_WG, q_, tracking_ ? 0 : 3, q)) {
      tracking_ = false;
      if (!internal::reach(arm_, X_WG, arm_.q_ready, 5, q)) {
        reason_ = "the arm's IK found no configuration for the hand at " + vec(X_WG.translation());
        return "unreachable";
      }
    }
    tracking_ = true;
    q_ = q;
    if (++steps_ % check_every_ == 0) {
      const std::string hit = internal::arm_collision(arm_, q_, false, false);
      if (!hit.empty()) {
        reason_ = hit + " with the hand at " + vec(X_WG.translation());
        return "collision";
      }
    }
    return "";
  }
  const std::string& reason() const { return reason_; }
  const Eigen::VectorXd& q() const { return q_; }

 private:
  internal::ArmWorld& arm_;
  int check_every_;
  Eigen::VectorXd q_;
  bool tracking_ = false;
  int steps_ = 0;
  std::string reason_;
};

// One straight-line motion of the hand from A to B while the fingers go from separation s0 to s1.
struct Segment {
  Isometry3d A, B;
  double s0 = 0, s1 = 0;
  int steps = 1;
  const char* phase = "";
  bool carrying = false;    // the object should be in the hand
  bool grip_after = false;  // measure the grip at the end (the close is done)
};

Segment segment(const Isometry3d& A, const Isometry3d& B, double s0, double s1, double min_time,
                const PickPlaceExecOptions& o) {
  const double t = std::max({min_time, (B.translation() - A.translation()).norm() / o.speed,
                             rotation_angle(A, B) / o.angular_speed});
  Segment seg{A, B, s0, s1, std::max(1, static_cast<int>(std::ceil(t / o.physics.control_dt)))};
  return seg;
}

Isometry3d waypoint(const Segment& seg, int k) {
  return interpolate(seg.A, seg.B, static_cast<double>(k) / seg.steps);
}

// A dry run of the arm over the whole path from q0: "" or the end it would meet, with `reason`.
std::string dry_run(ArmFollower& arm, const Eigen::VectorXd& q0, const std::vector<Segment>& path,
                    std::string& reason) {
  arm.start(q0);
  for (const Segment& seg : path) {
    for (int k = 1; k <= seg.steps; ++k) {
      const std::string end = arm.follow(waypoint(seg, k));
      if (!end.empty()) {
        reason = arm.reason();
        return end;
      }
    }
  }
  return "";
}

// The arm's start at the pre-grasp: the IK solution from the ready pose, else from seeded random
// configurations, the first whose dry run over the path is clear. "" or the first attempt's end.
std::string choose_arm_start(internal::ArmWorld& arm, const Isometry3d& X_WG_pre,
                             const std::vector<Segment>& path, const PickPlaceExecOptions& o,
                             Eigen::VectorXd& q0, std::string& reason) {
  ArmFollower follower(arm, o.collision_check_every);
  std::mt19937 rng(1);
  std::string first_end, first_reason;
  int tried = 0;
  for (int attempt = 0; attempt < o.arm_start_attempts; ++attempt) {
    Eigen::VectorXd seed = arm.q_ready;
    for (int j = 0; attempt > 0 && j < arm.model.nq; ++j)
      seed[j] =
          std::uniform_real_distribution<double>(arm.model.q_lower[j], arm.model.q_upper[j])(rng);
    if (!internal::reach(arm, X_WG_pre, seed, attempt == 0 ? 20 : 2, q0)) continue;
    ++tried;
    std::string why;
    const std::string end = dry_run(follower, q0, path, why);
    if (end.empty()) return "";
    if (first_end.empty()) first_end = end, first_reason = why;
  }
  if (tried == 0) {
    reason = "the arm's IK found no configuration at the pre-grasp";
    return "unreachable";
  }
  reason = "no arm configuration of " + std::to_string(tried) +
           " tried at the pre-grasp tracks the path clear; the first: " + first_reason;
  return first_end;
}

// The simulated hand: two pads in the contact engine.
class Hand {
 public:
  Hand(const PickPlaceExecOptions& o, PhysicsModel& model, PhysicsData& data, int object_body)
      : o_(o), model_(model), data_(data), object_(object_body) {}

  // Pad frames in G at separation s (between the pads' inner faces).
  Isometry3d pad_pose(const Isometry3d& X_WG, double s, int side) const {
    const double y = (side == 0 ? 1.0 : -1.0) * (s / 2 + o_.pad.box_size.y() / 2);
    return X_WG * Eigen::Translation3d(0, y, 0);
  }

  // One control step with the hand's reference at X_WG and the fingers at separation s.
  Status step(const Isometry3d& X_WG, double s) {
    for (int side = 0; side < 2; ++side) {
      PhysicsData::PadDrive& pad = data_.pads[side];
      pad.X_WRef = pad_pose(X_WG, s, side);
      pad.force_limit.setConstant(1e30);
      pad.force_limit[1] = o_.grip_force;  // along G y: the fingers' force limit
    }
    return sim::step(model_, data_);
  }

  // Normal force (N) of each pad on the object, last solver step.
  double grip(int side) const {
    const int pad = model_.pads()[side];
    double f = 0;
    for (const Contact& c : data_.contacts)
      if ((c.body_a == pad && c.body_b == object_) || (c.body_b == pad && c.body_a == object_))
        f += c.force.x();
    return f;
  }

  // The TCP frame the pads actually make: their midpoint, the first pad's orientation.
  Isometry3d actual_X_WG() const {
    const Isometry3d& L = data_.X_WB[model_.pads()[0]];
    const Isometry3d& R = data_.X_WB[model_.pads()[1]];
    Isometry3d X = L;
    X.translation() = (L.translation() + R.translation()) / 2;
    return X;
  }

 private:
  const PickPlaceExecOptions& o_;
  PhysicsModel& model_;
  PhysicsData& data_;
  int object_;
};

Status check_input(const Scene& scene, const ObjectPrimitive& perceived,
                   const PickPlaceParameter& p) {
  if (scene.objects.empty()) return Status::error("pick-place: the scene has no object");
  if (!p.X_OG.matrix().allFinite() || !p.X_WO_place.matrix().allFinite() || !std::isfinite(p.width))
    return Status::error("pick-place: the parameter has non-finite entries");
  if (!(p.width > 0)) return Status::error("pick-place: the parameter's width must be positive");
  if (!perceived.X_WO.matrix().allFinite() || !perceived.dimensions.allFinite() ||
      !(perceived.dimensions.minCoeff() > 0))
    return Status::error("pick-place: the perceived primitive is not finite and positive");
  return Status::ok();
}

}  // namespace

Status execute_pick_place(const Scene& scene, const ObjectPrimitive& perceived,
                          const PickPlaceParameter& parameter, const PickPlaceExecOptions& options,
                          PickPlaceResult& out, const PickPlaceObserver& observer) {
  out = PickPlaceResult();
  PIVOT_RETURN_IF_ERROR(check_input(scene, perceived, parameter));
  PIVOT_RETURN_IF_ERROR(check_options(options));
  internal::ArmWorld arm;
  PIVOT_RETURN_IF_ERROR(internal::make_arm_world(scene, nullptr, options.arm_clearance, arm));

  // The hand's way points, from the perceived object and the parameter.
  const Isometry3d X_WG_pick = perceived.X_WO * parameter.X_OG;
  const Isometry3d X_WG_place = parameter.X_WO_place * parameter.X_OG;
  const Isometry3d X_WG_pre = X_WG_pick * Eigen::Translation3d(0, 0, -options.approach_distance);
  const Vector3d up(0, 0, std::max(options.lift_height, parameter.lift));
  const Isometry3d X_WG_lift = Eigen::Translation3d(up) * X_WG_pick;
  const Isometry3d X_WG_above = Eigen::Translation3d(up) * X_WG_place;
  const Isometry3d X_WG_retreat =
      X_WG_place * Eigen::Translation3d(0, 0, -options.approach_distance);
  const double open = std::min(parameter.width + 2 * options.finger_clearance, options.max_opening);
  const double closed = std::max(0.0, parameter.width - 0.04);  // past the object: the force limit

  // The world: the true scene's shelf and objects, and the two pads open at the pre-grasp.
  Scene world = scene;
  world.robot.urdf.clear();
  PhysicsModel model;
  PIVOT_RETURN_IF_ERROR(build_physics_model(world, options.physics, nullptr, {}, model));
  PIVOT_RETURN_IF_ERROR(model.add_pad(
      "finger_left", options.pad,
      X_WG_pre * Eigen::Translation3d(0, open / 2 + options.pad.box_size.y() / 2, 0)));
  PIVOT_RETURN_IF_ERROR(model.add_pad(
      "finger_right", options.pad,
      X_WG_pre * Eigen::Translation3d(0, -(open / 2 + options.pad.box_size.y() / 2), 0)));
  PhysicsData data(model);
  const int object = 0;
  Hand hand(options, model, data, object);
  // The perceived frame carried with the true object.
  const Isometry3d X_OtrueOperc = data.X_WO(model, object).inverse() * perceived.X_WO;
  const auto believed_X_WO = [&] { return data.X_WO(model, object) * X_OtrueOperc; };

  // The path: approach, close, hold, lift, carry, lower, open, retreat, settle.
  std::vector<Segment> path{
      segment(X_WG_pre, X_WG_pre, open, open, 0.05, options),
      segment(X_WG_pre, X_WG_pick, open, open, 0.1, options),
      segment(X_WG_pick, X_WG_pick, open, closed, options.close_time, options),
      segment(X_WG_pick, X_WG_pick, closed, closed, options.hold_time, options),
      segment(X_WG_pick, X_WG_lift, closed, closed, 0.2, options),
      segment(X_WG_lift, X_WG_above, closed, closed, 0.2, options),
      segment(X_WG_above, X_WG_place, closed, closed, 0.2, options),
      segment(X_WG_place, X_WG_place, closed, open, options.close_time, options),
      segment(X_WG_place, X_WG_retreat, open, open, 0.1, options),
      segment(X_WG_retreat, X_WG_retreat, open, open, options.settle_time, options)};
  const char* phases[] = {"pre-grasp", "approach", "close", "hold",    "lift",
                          "carry",     "lower",    "open",  "retreat", "settle"};
  for (std::size_t i = 0; i < path.size(); ++i) path[i].phase = phases[i];
  path[3].grip_after = true;
  for (int i = 4; i <= 6; ++i) path[i].carrying = true;

  // The arm's start, chosen by dry runs of the whole path (the arm ignores the physics).
  Eigen::VectorXd q0;
  std::string reason;
  std::string end = choose_arm_start(arm, X_WG_pre, path, options, q0, reason);
  out.before_motion = !end.empty();
  ArmFollower follower(arm, options.collision_check_every);
  follower.start(q0);
  int lost_steps = 0;
  bool dropped = false;
  Isometry3d X_GO_held = Isometry3d::Identity();
  for (const Segment& seg : path) {
    for (int k = 1; k <= seg.steps && end.empty(); ++k) {
      const Isometry3d X_WG = waypoint(seg, k);
      end = follower.follow(X_WG);
      if (!end.empty()) {
        reason = follower.reason();
        break;
      }
      const double separation = seg.s0 + (seg.s1 - seg.s0) * k / seg.steps;
      PIVOT_RETURN_IF_ERROR(hand.step(X_WG, separation));
      if (observer) {
        PickPlaceStep step;
        step.time = data.time;
        step.phase = seg.phase;
        step.X_WG_command = X_WG;
        step.X_WG_actual = hand.actual_X_WG();
        step.separation = separation;
        step.grip_left = hand.grip(0), step.grip_right = hand.grip(1);
        step.X_WO = data.X_WO(model, object);
        step.q_arm = &follower.q();
        step.model = &model, step.data = &data;
        observer(step);
      }
      if (seg.carrying) {
        const Isometry3d X_GO = hand.actual_X_WG().inverse() * data.X_WO(model, object);
        out.max_slip =
            std::max(out.max_slip, (X_GO.translation() - X_GO_held.translation()).norm());
        lost_steps = hand.grip(0) <= 0 && hand.grip(1) <= 0 ? lost_steps + 1 : 0;
        if (lost_steps >= 5) dropped = true;
      }
    }
    if (seg.grip_after && end.empty()) {
      out.min_grip_force = std::min(hand.grip(0), hand.grip(1));
      X_GO_held = hand.actual_X_WG().inverse() * data.X_WO(model, object);
    }
  }

  out.duration = data.time;
  out.X_WO_end = data.X_WO(model, object);
  const PoseComparison cmp = compare_object_poses(perceived, believed_X_WO(), parameter.X_WO_place);
  out.position_error = cmp.position_error;
  out.rotation_error = cmp.rotation_error;
  std::ostringstream why;
  why.precision(3);
  if (!end.empty()) {
    out.end = end;
    out.reason = reason;
    return Status::ok();
  }
  const bool released = hand.grip(0) <= 0 && hand.grip(1) <= 0;
  const bool within = out.position_error <= options.position_tolerance &&
                      out.rotation_error <= options.rotation_tolerance;
  why << "ended " << out.position_error * 100 << " cm and " << out.rotation_error * 180 / M_PI
      << "° from the placement; grip " << out.min_grip_force << " N, slip " << out.max_slip * 100
      << " cm";
  if (within && released) {
    out.success = true;
    out.end = "placed";
  } else if (out.min_grip_force < 0.25 * options.grip_force) {
    out.end = "missed";
  } else if (dropped) {
    out.end = "dropped";
  } else if (out.max_slip > options.slip_distance) {
    out.end = "slipped";
  } else {
    out.end = "misplaced";
    if (!released) why << "; still in the fingers";
  }
  out.reason = why.str();
  return Status::ok();
}

}  // namespace pivot::sim
