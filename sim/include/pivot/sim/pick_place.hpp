// Pick-and-place in the simulator (paper appendix D.1): a reachability and collision predicate for
// core's parameter generation built on the scene's Panda (inverse kinematics; FCL on the URDF's
// collision shapes against the shelf boards and the object), and the execution of one parameter in
// the contact engine with the Franka Hand's two fingers as driven pads that really touch the
// object: approach, close to a grip force, lift, carry, lower, open, retreat. Whether the object is
// held is the contact engine's friction, not a rule. docs/pick_place.md.
//
// Frames and units: world W, object O, the hand's TCP frame G (fingers close along ±G y, the hand
// approaches along +G z): see pivot/pick_place.hpp. Metres, radians, seconds, newtons, kilograms.
#pragma once

#include <Eigen/Geometry>
#include <functional>
#include <string>

#include "pivot/perception.hpp"
#include "pivot/pick_place.hpp"
#include "pivot/sim/physics.hpp"
#include "pivot/sim/scene.hpp"

namespace pivot::sim {

struct PickPlaceExecOptions {
  // The contact engine's settings; dynamic mode (momentum carried) so that a dropped object falls.
  PhysicsOptions physics = [] {
    PhysicsOptions o;
    o.inertia = true;
    o.arm_follows = false;  // the arm follows the hand here, not the HFVC fingertip
    return o;
  }();
  PadSpec pad;                      // each finger's pad (its friction: physics.friction.finger)
  double grip_force = 20.0;         // N each finger presses with (the Franka Hand: 70 N continuous)
  double finger_clearance = 0.005;  // m the fingers open beyond the width on each side
  double max_opening = kFrankaHandMaxOpening;  // m
  double approach_distance = 0.08;  // m straight along G z onto the grasp, and back after release
  // m the object is lifted above its pick pose before carrying (the parameter's lift where larger)
  double lift_height = 0.02;
  double speed = 0.1;          // m/s of the hand's straight-line motions
  double angular_speed = 0.5;  // rad/s
  double close_time = 0.3;     // s to close the fingers, then hold_time to settle the grip
  double hold_time = 0.3;
  double settle_time = 0.3;     // s after the retreat before the object's pose is measured
  double slip_distance = 0.01;  // m of object motion relative to the hand that counts as a slip
  double position_tolerance = 0.015, rotation_tolerance = 0.17453292519943295;  // 1.5 cm, 10°
  double arm_clearance = 0.005;   // m the shelf boards are grown by for the arm's collision check
  int collision_check_every = 5;  // control steps between the arm's collision checks
  // Arm start configurations tried at the pre-grasp (the IK solution from the ready pose, then
  // from seeded random configurations): the first whose dry run over the whole path tracks clear
  // is the one executed (the arm follows the commanded hand, not the physics, so the dry run is
  // exactly what the execution's arm will do).
  int arm_start_attempts = 8;
};

struct PickPlaceResult {
  bool success = false;  // object ended within the tolerances of X_WO_place (over the
                         // primitive's symmetries) and released
  // end: "placed", "misplaced" (released off the tolerance), "missed" (the fingers closed without
  // holding it), "slipped" (moved by more than slip_distance in the hand), "dropped" (lost both
  // fingers while carried), "unreachable" (the arm's IK failed on the way), "collision" (the arm or
  // hand hit the shelf). reason: one sentence with the numbers.
  std::string end, reason;
  double position_error = 0, rotation_error = 0;  // m, rad: the perceived frame carried with the
                                                  // true object, against X_WO_place
  Eigen::Isometry3d X_WO_end = Eigen::Isometry3d::Identity();  // the true object's pose at the end
  double duration = 0;                                         // simulated seconds
  // The end was found by the arm's dry runs before anything moved ("unreachable" or "collision"
  // for every start tried): nothing was executed and the scene is as it was.
  bool before_motion = false;
  double max_slip = 0;        // m, the object's largest displacement in the hand while carried
  double min_grip_force = 0;  // N, the smaller finger's normal force at the end of the close
};

// One control step of an execution, as an observer sees it after the contact engine's step.
struct PickPlaceStep {
  double time = 0;         // s simulated
  const char* phase = "";  // "pre-grasp", "approach", "close", "hold", "lift", "carry",
                           // "lower", "open", "retreat", "settle"
  Eigen::Isometry3d X_WG_command = Eigen::Isometry3d::Identity();  // the hand's reference (TCP)
  Eigen::Isometry3d X_WG_actual = Eigen::Isometry3d::Identity();   // the pads' midpoint
  double separation = 0;                 // m, commanded between the pads' inner faces
  double grip_left = 0, grip_right = 0;  // N, each pad's normal force on the object
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  // the true object
  const Eigen::VectorXd* q_arm = nullptr;  // the arm following the hand (joint positions)
  const PhysicsModel* model = nullptr;     // the engine's model and state, to draw or log
  const PhysicsData* data = nullptr;
};
using PickPlaceObserver = std::function<void(const PickPlaceStep&)>;

// Executes one parameter on the true scene (scene.objects[0] at its true pose; `perceived` is what
// the robot believes, the parameter is relative to it). Errors only for bad input (no object, no
// robot, a non-finite parameter or a width that is not positive, bad options) or a broken robot
// (the URDF does not load), never for a failed grasp: that is a result with success = false.
// `observer`, when given, sees every control step that ran (none when the arm's dry runs found
// the path blocked); it does not change what happens.
Status execute_pick_place(const Scene& scene, const ObjectPrimitive& perceived,
                          const PickPlaceParameter& parameter, const PickPlaceExecOptions& options,
                          PickPlaceResult& out, const PickPlaceObserver& observer = {});

// A reachability/collision predicate for generate_pick_place_parameters built on the scene's arm
// and shelf: the TCP at X_WG and backed off along −G z by the approach distance is reached by IK,
// and at both the arm's and hand's collision shapes (the closed-finger block aside, which stands
// for fingers that are open around the object) clear the shelf boards grown by 5 mm, and the arm's
// links other than the hand clear the perceived object. Up to arm_configurations IK solutions are
// tried for one that is clear: the one seeded from the scene's ready pose, then ones from a fixed
// sequence of in-limit configurations (the redundant arm's elbow may clear a wall one solution
// hits), so the answer for a pose is the same whatever was asked before. A scene without a robot,
// a URDF that does not load or arm_configurations < 1 gives a predicate that refuses everything.
// Not thread-safe (it reuses one kinematics workspace); copies share it.
std::function<bool(const Eigen::Isometry3d& X_WG)> pick_place_reachability(
    const Scene& scene, const ObjectPrimitive& perceived, int arm_configurations = 4);

}  // namespace pivot::sim
