// Closed-loop execution of one HFVC skill parameter (paper appendix B.3): approach the contact
// point, detect the contact from the measured wrench, then synthesise a hybrid command every
// control step from the fed-back object pose until neither the position nor the rotation error
// to the subgoal has improved for 0.1 s. The robot is abstract (SkillRobot): the simulator
// implements it (sim/skill_robot.hpp), a real arm's driver can too.
//
// Frames and units: world W, object frame O of the perceived primitive; metres, radians,
// seconds, newtons.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <functional>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "pivot/hfvc.hpp"
#include "pivot/hfvc_shelf.hpp"
#include "pivot/logs/status.hpp"
#include "pivot/perception.hpp"
#include "pivot/skill_parameters.hpp"

namespace pivot {

// What the executor sees each control step.
struct HandObservation {
  double time = 0.0;                                       // s
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  // object pose estimate (frame O)
  Eigen::Vector3d p_WH = Eigen::Vector3d::Zero();          // the hand's fingertip centre
  Vector6d wrench_W = Vector6d::Zero();                    // measured contact wrench on the hand
};

// The robot the executor commands. Implementations report bad states through Status.
class SkillRobot {
 public:
  SkillRobot() = default;
  virtual ~SkillRobot() = default;
  SkillRobot(const SkillRobot&) = delete;
  SkillRobot& operator=(const SkillRobot&) = delete;

  [[nodiscard]] virtual double control_period() const = 0;  // s
  [[nodiscard]] virtual double hand_radius() const = 0;     // m: fingertip centre to its surface
  // m: 0 for a point contact, else the half side of the square patch the fingertip presses
  // flat on a surface (HfvcTask::hand_patch_half_size).
  [[nodiscard]] virtual double hand_patch_half_size() const = 0;
  // Moves the hand, out of contact, to the fingertip centre p_WH, its contact face pointing
  // along the unit approach direction and, for a patch, one of its edges level (horizontal when
  // the approach is). Errors: unreachable.
  [[nodiscard]] virtual logs::Status place_hand(const Eigen::Vector3d& p_WH,
                                                const Eigen::Vector3d& approach_W) = 0;
  // Holds `command` until the next one.
  [[nodiscard]] virtual logs::Status command(const HfvcCommand& command) = 0;
  // Advances one control period.
  [[nodiscard]] virtual logs::Status step() = 0;
  [[nodiscard]] virtual logs::Status observe(HandObservation& out) = 0;
};

struct ExecutionOptions {
  HfvcOptions hfvc;
  ContactModeOptions modes;
  // Find the contacts and their modes again at every control step (HfvcTask::planes); false:
  // once, at the contact, for the whole skill.
  bool update_contacts = true;
  // The velocity/force split per motion (the parameter's MotionType), as measured best on
  // bench_skill's 130 scenes (docs/skills.md): slides and pivots leave the motions the contacts
  // forbid to force control, pushes and topples keep maximum velocity control.
  HfvcSplit split_slide = HfvcSplit::kMinimal;
  HfvcSplit split_push = HfvcSplit::kMaximal;
  HfvcSplit split_pivot = HfvcSplit::kMinimal;
  HfvcSplit split_topple = HfvcSplit::kMaximal;
  // The hand's normal-force floor, as a share of the object's weight, for a cuboid toppled from a
  // front or side face (HfvcTask::hand_normal_force_per_weight; other parameters keep
  // HfvcOptions'): the least balancing force leaves the box on the edge of tipping, and pressing
  // harder on a vertical face adds tipping moment (on the top face it would add to the floor's
  // load instead; cylinders did worse with it). Measured on bench_skill's 130 scenes
  // (docs/skills.md).
  double side_topple_normal_force_per_weight = 1.0;
  // The fingertip's friction coefficient (1.0 in the authors' simulation) and how far inside its
  // cone a parameter's motion must be to be tried (pull_obstruction): a contact point that the
  // asked motion moves within 90° − atan(hand_friction) − pull_margin of its outward normal would
  // need the hand to pull. pull_margin < 0 turns the check off.
  double hand_friction = 1.0;
  double pull_margin = 0.0;  // rad (10° rejected 28 fewer on 130 scenes; neither lost a success)
  // A topple must be able to start (topple_obstruction): checked with the fingertip's and the
  // floor's friction both multiplied by this slack; ≤ 0 turns the check off.
  double topple_friction_slack = 1.25;
  double topple_wall_reach = 0.02;  // m: a wall across the edge this close: not checked
  // A translation must be able to start (translation_obstruction), with the same slack on the
  // frictions; ≤ 0 turns the check off. Walls within slide_wall_reach of the object may hold it.
  double slide_friction_slack = 1.25;
  double slide_wall_reach = 0.02;  // m
  double standoff = 0.015;              // m: the approach starts this far off the surface
  double clearance = 0.002;             // m: the fingertip's room required at the approach start
  // m: and at the subgoal, pressing on the contact that moved with the object (negative: that
  // much overlap is let through, for the estimate's error; -inf: not checked).
  double end_clearance = -0.003;
  // The first control step, synthesised before the approach at the estimated pose with the
  // contact where the parameter puts it: a parameter whose force QP leaves more than this share
  // of the object's weight unbalanced (HfvcStepReport::balance_residual) is rejected: no contact
  // forces move the object as asked from where it is. Infinity: not checked. On bench_skill's 130
  // scenes, 0.3 rejects 384 of 853 executions, 29 of them reaching the label (docs/skills.md).
  double max_start_residual = 0.3;
  double approach_speed = 0.05;         // m/s
  double approach_overshoot = 0.03;     // m past the expected contact before "no contact"
  double contact_force = 0.05;          // N: measured force that means contact (a 20 g object
                                        // slides at 0.1 N)
  double stall_time = 0.1;              // s without improvement ends the skill (B.3)
  double termination_grace = 0.3;       // s after contact before the rule applies: the hand's drive
                                        // needs this long to build up the force that moves things
  // N: the hand's measured contact force growing past its largest value so far by more than this
  // also counts as progress (≤ 0: not counted). A velocity-controlled direction that the object
  // resists builds force as the hand's reference leads it; a heavy object starts to slide only once
  // that force passes friction's limit, which can take longer than termination_grace. The rule
  // ends the skill once the force has stopped growing (the drive's limit) and nothing moves.
  double force_improvement = 0.25;
  double position_improvement = 5e-4;   // m: smaller changes are not improvements
  double rotation_improvement = 0.005;  // rad
  double time_limit = 6.0;              // s of HFVC execution
  // Consecutive steps without a synthesised command (a failed velocity step, an Ipopt failure)
  // end the skill after this many (0.5 s). An infeasible force step is not one: it commands the
  // least-violating force, and whether that moves the object is the termination rule's to judge.
  int max_synthesis_failures = 50;
  // The strict label, within_tolerance: the planner's goal test (appendix C).
  double position_tolerance = 0.015;                // m
  double rotation_tolerance = 0.17453292519943295;  // rad (10°)
  // The precondition label (docs/skills.md, "The label"): the reached pose is in the subgoal's
  // stable pose (B.4: "otherwise the preconditions would not be satisfied") and the object was
  // brought most of the way there: its ADD to the subgoal (the appendix's error measure, Figures 8
  // and 9) is at most label_remaining times the ADD it started with.
  double label_remaining = 0.5;
};

// What became of an execution, for tables of failures: which are physics and which are ours.
enum class ExecutionOutcome {
  kSuccess,          // within the planner's tolerance (the strict label)
  kMostOfTheWay,     // the precondition label holds, but not the strict one
  kRejected,         // never executed (no room for the hand, unreachable)
  kNoContact,        // the approach never touched the object
  kWrongStablePose,  // ended in a stable pose that is neither the start's nor the subgoal's, or
                     // tipped over on a motion that keeps its stable pose
  kDidNotTopple,     // a topple whose object stayed in its starting stable pose
  kNoMotion,         // moved less than 5 mm and 3°
  kLostContact,      // the hand felt no force for a third of the steps or more: it would have to
                     // pull, or the object got away from it
  kUnwantedYaw,      // turned farther from the subgoal's rotation than it started, past tolerance
  kPartial,          // moved towards the subgoal, but not most of the way
};
[[nodiscard]] const char* execution_outcome_name(ExecutionOutcome outcome);

enum class ExecutionEnd {
  kStalled,  // the termination rule fired (the normal end)
  kTimeLimit,
  kRejected,         // the parameter cannot be executed (no room for the hand, unreachable)
  kNoContact,        // the approach never touched the object
  kSynthesisFailed,  // too many consecutive steps without a synthesised command
};
[[nodiscard]] const char* execution_end_name(ExecutionEnd end);

struct ExecutionResult {
  ExecutionEnd end = ExecutionEnd::kRejected;
  std::string reason;  // why it ended, for people
  // The precondition label: in the subgoal's stable pose, most of the way there by ADD (see
  // ExecutionOptions::label_remaining), or within the strict tolerance. The one the precondition
  // model learns.
  bool precondition_satisfied = false;
  // The strict label: within position_tolerance and rotation_tolerance of the subgoal, in its
  // stable pose (the planner's goal test).
  bool within_tolerance = false;
  ExecutionOutcome outcome = ExecutionOutcome::kRejected;
  Eigen::Isometry3d X_WO_start = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WO_reached = Eigen::Isometry3d::Identity();
  double position_error = 0.0;  // m, reached vs subgoal
  double rotation_error = 0.0;  // rad, over the primitive's symmetries
  double add = 0.0;             // m: mean distance of the primitive's support points
  bool same_stable_pose = false;
  // The same errors of the start pose, against the subgoal.
  double start_position_error = 0.0, start_rotation_error = 0.0, start_add = 0.0;
  double duration = 0.0;           // s, approach and HFVC
  double approach_duration = 0.0;  // s
  int control_steps = 0;           // HFVC steps executed (the last synthesis,
                                   // which ended the loop, is not)
  int synthesis_failures = 0;      // of those, with a failed synthesis (any reason)
  int infeasible_force_steps = 0;  // of the failed, least-violating force commanded
  int force_controlled_steps = 0;  // steps with force-controlled directions
  int contact_lost_steps = 0;      // steps whose measured hand force was below contact_force
  // The force QP's balance residual of the first step (a share of the object's weight,
  // HfvcStepReport::balance_residual), synthesised at the estimated start pose before the
  // approach (ExecutionOptions::max_start_residual); NaN where it was not synthesised (rejected
  // before, or a synthesis error).
  double start_residual = std::numeric_limits<double>::quiet_NaN();
  std::vector<EnvironmentContact> contacts;        // with their modes
  Eigen::Vector3d p_OH = Eigen::Vector3d::Zero();  // where the hand touched, in O
};

// One step as the observer sees it: during the approach `report` is empty (approach true).
struct ExecutionStep {
  bool approach = false;
  const HandObservation* observation = nullptr;
  const HfvcCommand* command = nullptr;
  const HfvcStepReport* report = nullptr;
  const logs::Status* synthesis = nullptr;
};
using ExecutionObserver = std::function<void(const ExecutionStep&)>;

// The task: the perceived object at X_WO (object.X_WO), the environment planes, the parameter.
struct ExecutionTask {
  ObjectPrimitive object;
  std::vector<EnvironmentPlane> planes;
  HfvcParameter parameter;
  double mass = 0.3;  // kg, the object's (an estimate is enough)
};

// Runs one execution. Returns an error only for bad input or a robot failure (a non-finite
// observation, a robot error); every way a skill can fail is an ExecutionResult with a reason.
// The loop is bounded by options.time_limit (never hangs).
[[nodiscard]] logs::Status execute_hfvc(const ExecutionTask& task, SkillRobot& robot,
                                        const ExecutionOptions& options,
                                        HfvcSynthesizer& synthesizer, ExecutionResult& result,
                                        const ExecutionObserver& observer = {});

// Why the hand cannot start the approach of `parameter` (empty when it can): the fingertip (a
// sphere of hand_radius, or a square patch of half side hand_patch_half_size and thickness
// 2·hand_radius, held with an edge level) at the approach start must be clear of every plane it
// hangs over by options.clearance. Catches contacts on a face against the floor or a wall, and low
// contacts. At the subgoal, where the contact has moved with the object, the fingertip's thickness
// must still fit (by options.end_clearance; its patch's side is not counted): catches topples that
// end with the contact's face pressed on a wall. Then the motion must not need a pull
// (pull_obstruction), and a topple or a translation must be able to start (topple_obstruction,
// translation_obstruction).
[[nodiscard]] std::string approach_obstruction(const ObjectPrimitive& object,
                                               std::span<const EnvironmentPlane> planes,
                                               const HfvcParameter& parameter, double hand_radius,
                                               double hand_patch_half_size,
                                               const ExecutionOptions& options);

// Why no contact forces can start `parameter`'s motion (empty when some can): the skill's first
// control step, synthesised at the object's pose (object.X_WO) with the hand touching at the
// parameter's contact point and the contacts and modes found there for the motion to the subgoal,
// leaves more than options.max_start_residual of the object's weight unbalanced
// (HfvcStepReport::balance_residual, with the hand's default normal-force floor: whether any force
// balances, not how hard the skill will press). `residual` receives that share (NaN when the step
// failed for another reason: not rejected). The synthesizer's task is replaced. Checks nothing
// (empty) when max_start_residual is infinite.
[[nodiscard]] std::string start_balance_obstruction(const ObjectPrimitive& object, double mass,
                                                    std::span<const EnvironmentPlane> planes,
                                                    const HfvcParameter& parameter,
                                                    double hand_patch_half_size,
                                                    const ExecutionOptions& options,
                                                    HfvcSynthesizer& synthesizer,
                                                    double* residual = nullptr);

// Why the hand cannot drive `parameter`'s motion (empty when it can): the fingertip only pushes,
// within its friction cone, so the hand does work on the object only when the contact point's
// velocity is more than 90° − atan(hand_friction) from the contact's outward normal. Every asked
// motion needs work (floor friction, or raising the centre of mass): closer to the normal than
// that, less options.pull_margin, it is a pull. The velocity is the contact point's at the start
// of the constant-screw motion from the object's pose to the subgoal (a translation, or a turn
// about the fixed axis of the two poses: a topple's pivot edge, a pivot's vertical axis).
[[nodiscard]] std::string pull_obstruction(const ObjectPrimitive& object,
                                           const HfvcParameter& parameter,
                                           const ExecutionOptions& options);

// Why a topple cannot start (empty when it can, or when `parameter` is no topple): quasi-static,
// at the start pose, the object turns about the fixed axis of its pose and the subgoal (the pivot
// edge on the floor) only if some hand force N·f̂, f̂ in the fingertip's friction cone, gives a
// tipping moment about that edge larger than its weight's, while the floor's reaction at the edge,
// −(N·f̂ + m·g), stays inside the floor's friction cone. Both are linear in N per direction f̂, so
// each of a fine set of directions over the cone gives an interval of N/mg, and the topple can
// start when one interval is not empty, for the hand's force anywhere on its patch (a square of
// half side hand_patch_half_size about the contact point, one edge level). Frictions are options.hand_friction and
// options.modes.floor_friction, both times options.topple_friction_slack. Not checked (empty)
// when a wall across the edge (its normal within 30° of the axis) is within
// options.topple_wall_reach of the object (the box slides along it as it tips; its friction and
// its hold on the yaw are not modelled), or when the subgoal was moved against a wall. A wall along
// the edge cannot hold it (the box tips into it or away from it) and does not stop the check.
[[nodiscard]] std::string topple_obstruction(const ObjectPrimitive& object,
                                             std::span<const EnvironmentPlane> planes,
                                             const HfvcParameter& parameter,
                                             double hand_patch_half_size,
                                             const ExecutionOptions& options);

// Why a translation cannot start (empty when it can, or when `parameter` turns the object):
// quasi-static, the object slides along the translation t̂ only if a hand force N·f̂, f̂ in the
// fingertip's friction cone, balances the floor's sliding friction μ_f(mg − N·f̂_z) against t̂ with
// nothing left across t̂, except what a wall the object slides along (within
// options.slide_wall_reach, its normal across t̂) takes by its normal force, less that wall's
// friction along t̂. The moment about the vertical is not judged. Per wall side this is a linear
// program over the cone's disc of tangential forces, solved in closed form. Frictions are
// options.hand_friction, options.modes.floor_friction and wall_friction, times
// options.slide_friction_slack. A lying cylinder rolls: not judged.
[[nodiscard]] std::string translation_obstruction(const ObjectPrimitive& object,
                                                  std::span<const EnvironmentPlane> planes,
                                                  const HfvcParameter& parameter,
                                                  const ExecutionOptions& options);

// The error measures of the result, also for tests: symmetry-aware rotation error (cuboids: the
// box's four proper symmetries; cylinders: the angle between axes), ADD over support points under
// the same symmetries (the least over them; cylinders: turns about the axis in 1° steps), and
// whether both poses rest on the same face (cuboids) or stand/lie alike (cylinders).
struct PoseComparison {
  double position_error = 0.0, rotation_error = 0.0, add = 0.0;
  bool same_stable_pose = false;
};
[[nodiscard]] PoseComparison compare_object_poses(const ObjectPrimitive& object,
                                                  const Eigen::Isometry3d& X_WA,
                                                  const Eigen::Isometry3d& X_WB);

// Where X_WB lies from X_WA as a planar delta {dx, dy, dyaw} (world x, y in metres; the turn about
// world z in radians), taken to B's symmetric equivalent nearest A (cuboids: the four proper
// symmetries), so that a box turned half a turn reads as the small turn it is; the yaw is that of
// the relative rotation's x axis. Cylinders: lying in both poses, the turn between the axes'
// horizontal directions within ±90°; standing in either, 0 (a turn about its own axis is no
// motion). World z is up.
[[nodiscard]] std::array<double, 3> planar_delta_over_symmetries(const ObjectPrimitive& object,
                                                                 const Eigen::Isometry3d& X_WA,
                                                                 const Eigen::Isometry3d& X_WB);

}  // namespace pivot
