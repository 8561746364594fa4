// The task planner (paper appendix C): a greedy real-time A* over object poses whose edges are
// skill parameters, scored by a learned precondition model (or any PreconditionScorer), with the
// parameters that reach the same subgoal pruned to one drawn in proportion to the softmax of their
// probabilities, and the search stopped as soon as a path to the goal is generated.
//
// State: the perceived object (its primitive at X_WO) in the perceived environment, with the
// object's points moved rigidly with it. Actions: what an ActionGenerator returns for a state (the
// HFVC parameters of B.1 after their filters; pick-and-place parameters). Transition: the action's
// subgoal pose is the successor's pose (the environment does not move).
//
// Costs: an edge costs d + w·θ (d metres and θ radians between the two poses, over the primitive's
// symmetries, w = rotation_weight, 0.5); the heuristic of a state entered with probability p is
// p·D(X_WO, X_Wg) + (1 − p)·failure_penalty, D measured as the edge cost.
//
// Frames and units: world W; metres, radians, seconds.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "pivot/hfvc_execution.hpp"
#include "pivot/logs/status.hpp"
#include "pivot/perception.hpp"
#include "pivot/skill_parameters.hpp"

namespace pivot {

enum class ActionKind { kHfvc, kPickPlace };

// One edge out of a state. Copyable.
struct PlannerAction {
  ActionKind kind = ActionKind::kHfvc;
  HfvcParameter hfvc;   // kHfvc: the parameter, generated from the state's primitive
  int pick_place = -1;  // kPickPlace: the generator's own index (see ActionGenerator)
  Eigen::Isometry3d X_WO_next = Eigen::Isometry3d::Identity();  // the successor's pose
  // Actions of one state with equal group reach the same successor pose; the planner keeps one of
  // them (HFVC: the subgoal's slot). Negative: never pruned.
  int group = -1;
  // Asked of the scorer (true), or fixed_probability taken as it is (false: an action whose
  // preconditions are checked geometrically, such as a collision-free, reachable pick-and-place).
  bool scored = true;
  double fixed_probability = 1.0;
  std::array<float, 12> q{};  // encode_parameter, filled by the planner for scored HFVC actions
};

// What a scorer sees for one expanded state. Points: x, y, z interleaved, world frame, the object's
// moved with the state; p_W_centroid their centroid (the encoding's origin, centroid_of_points).
struct PlanningScene {
  const ObjectPrimitive& object;  // X_WO: the state's pose
  std::span<const EnvironmentPlane> planes;
  std::span<const float> object_xyz, env_xyz;
  Eigen::Vector3d p_W_centroid = Eigen::Vector3d::Zero();
};

// The precondition model as the planner uses it: one call per expanded state with all its scored
// actions. Implementations: the in-process SIMD engine and the DDS client (tools/), FeasibleScorer.
class PreconditionScorer {
 public:
  virtual ~PreconditionScorer() = default;
  // Writes one probability in [0, 1] per action (actions.size() == probabilities.size()). Errors
  // (a model that cannot run, a peer that does not answer) end the planning round with that error.
  [[nodiscard]] virtual logs::Status score(const PlanningScene& scene,
                                           std::span<const PlannerAction> actions,
                                           std::span<double> probabilities) = 0;
  [[nodiscard]] virtual std::string name() const = 0;
  // Whether score_dynamics predicts where each action leaves the object (a model with the
  // dynamics head).
  [[nodiscard]] virtual bool has_dynamics() const { return false; }
  // As score(), and also, per action, the reached pose's planar delta from its subgoal: dx, dy
  // (metres, world axes) and dyaw (radians about world z through the subgoal's origin), as the
  // trainer's reached_delta (deltas.size() == actions.size()). Default: an error naming the scorer.
  [[nodiscard]] virtual logs::Status score_dynamics(const PlanningScene& scene,
                                                    std::span<const PlannerAction> actions,
                                                    std::span<double> probabilities,
                                                    std::span<std::array<double, 3>> deltas);
};

// The successor a planar delta (dx, dy, dyaw, as score_dynamics gives it) predicts from a subgoal
// pose: turned by dyaw about world z through the subgoal's origin, then shifted by (dx, dy, 0).
[[nodiscard]] Eigen::Isometry3d apply_planar_delta(const Eigen::Isometry3d& X_WO_subgoal,
                                                   const std::array<double, 3>& delta);

// Every action feasible (p = 1): the paper's No-PC ablation. Copyable.
class FeasibleScorer final : public PreconditionScorer {
 public:
  [[nodiscard]] logs::Status score(const PlanningScene& scene,
                                   std::span<const PlannerAction> actions,
                                   std::span<double> probabilities) override;
  [[nodiscard]] std::string name() const override { return "feasible"; }
};

// The actions out of a state. `depth` is the state's depth in the search (0: the perceived one).
class ActionGenerator {
 public:
  virtual ~ActionGenerator() = default;
  [[nodiscard]] virtual logs::Status actions(const ObjectPrimitive& state,
                                             std::span<const EnvironmentPlane> planes, int depth,
                                             std::vector<PlannerAction>& out) = 0;
};

// The HFVC parameters of B.1 (generate_parameters) whose approach has room for the hand
// (approach_obstruction), grouped by subgoal slot; with a goal set, also those of the
// goal-directed subgoal (goal_subgoal, slot kGoalSubgoalSlot) and, where set_goal_topples asks
// for them, the goal-directed topples (goal_topple_subgoals). Copyable.
class HfvcActionGenerator final : public ActionGenerator {
 public:
  HfvcActionGenerator(double hand_radius, double hand_patch_half_size)
      : hand_radius_(hand_radius), hand_patch_half_size_(hand_patch_half_size) {}
  void set_goal(const Eigen::Isometry3d& X_WO_goal, const GoalSubgoalOptions& options = {}) {
    has_goal_ = true;
    X_WO_goal_ = X_WO_goal;
    goal_options_ = options;
  }
  // The execution's options and the object's mass (kg): the parameters the skill would reject
  // before it moves are not actions (approach_obstruction at every state; at the perceived state,
  // depth 0, also start_balance_obstruction: one force QP per parameter, too slow for every
  // expanded state, and deeper states are planned again from a new estimate before they are
  // executed). Until set, ExecutionOptions' defaults and a mass of 0.3 kg.
  void set_execution(const ExecutionOptions& options, double mass);
  // A B.1 subgoal that leaves more than this share of the object's extent, along either axis of
  // the floor's patch, beyond the patch's edge is not an action: an object resting that far over
  // the open front falls off once the hand lets go (0.25: the centre at least a quarter of the
  // extent inside the edge; 0.5 allows what the centre test of `penetration` allows). The
  // goal-directed subgoal is exempt: it goes where the goal rests.
  void set_overhang_limit(double share) { overhang_limit_ = share; }
  // A B.1 topple whose subgoal leaves less than this many metres between the object and an open
  // edge of the floor (one no wall stands along: the front, a missing back wall) is not an action:
  // a toppled object falls the last part of its turn freely, after sliding on the way, and a can
  // lands rolling; near an open edge it leaves the shelf. The default, 0, drops the topples that
  // would leave any part of the object over the edge (the floor's patch ends at the board's edge;
  // 0.03 m was chosen on a patch that reached 1.5–3.7 cm past it, docs/planner.md); negative: off.
  // The goal-directed topple is exempt, as above.
  void set_topple_edge_margin(double metres) { topple_edge_margin_ = metres; }
  // For a goal in another stable pose, also the slides to where a quarter turn lands the object on
  // the goal and, there, that turn (goal_topple_subgoals; off by default).
  void set_goal_topples(bool on) { goal_topples_ = on; }
  [[nodiscard]] logs::Status actions(const ObjectPrimitive& state,
                                     std::span<const EnvironmentPlane> planes, int depth,
                                     std::vector<PlannerAction>& out) override;

 private:
  double hand_radius_, hand_patch_half_size_;
  ExecutionOptions execution_;
  double mass_ = 0.3;
  double overhang_limit_ = 0.25;
  double topple_edge_margin_ = 0.0;
  std::shared_ptr<HfvcSynthesizer> synthesizer_;  // for the start check, made on first use
  bool has_goal_ = false;
  bool goal_topples_ = false;
  Eigen::Isometry3d X_WO_goal_ = Eigen::Isometry3d::Identity();
  GoalSubgoalOptions goal_options_;
};

// The least distance (metres) between the object at X_WO and an open edge of the floor patch it
// rests on best: an edge no side or back wall stands along (the front; the back of a shelf
// without a back wall). Negative: beyond the edge. +inf with no floor or no open edge.
[[nodiscard]] double open_edge_clearance(const ObjectPrimitive& object,
                                         const Eigen::Isometry3d& X_WO,
                                         std::span<const EnvironmentPlane> planes);

struct PlannerOptions {
  double budget = 30.0;               // s of wall-clock time; checked before each expansion
  int max_expansions = 10;            // states expanded at most
  int max_depth = 3;                  // actions in a plan at most
  double position_tolerance = 0.015;  // m, the goal test
  double rotation_tolerance = 0.17453292519943295;  // rad (10°)
  double rotation_weight = 0.5;                     // m per rad in edge costs and D
  double failure_penalty = 1.0;                     // the heuristic's (1 − p)·1
  // States are ordered by f = path_cost_weight·g + h (expansion, the goal state kept, the partial
  // plan's end). 1 is A*'s f; 0, the default, is greedy best-first on h alone: under A*'s f a
  // topple (g ≈ 0.8 for its quarter turn) is never expanded before the cheap pushes around the
  // start, so goals in another stable pose were out of reach (docs/planner.md measures both).
  double path_cost_weight = 0.0;
  // The heuristic's p: the edge into the state (false, the appendix) or the product of the
  // probabilities along the path from the start (true: a plan whose first skill is unlikely is
  // unlikely however sure its last one is). min_goal_probability then applies to that product.
  bool path_probability = false;
  // Same-subgoal pruning: weights exp(p / T) over the group's actions. The paper's softmax of the
  // probabilities is T = 1, under which p = 0.9 is drawn only e^0.89 ≈ 2.4 times as often as
  // p = 0.01; pivot draws at T = 0.1 (docs/planner.md measures both).
  bool prune_same_subgoal = true;
  double softmax_temperature = 0.1;
  // A generated goal state ends the search only when the edge into it is at least this likely
  // (the appendix stops at any; a path whose last skill the model gives 0.01 is no plan to
  // commit to while likelier ones may be an expansion away). Goal states are never expanded.
  double min_goal_probability = 0.1;
  // The paper's Dyn: a scored HFVC action's successor is its subgoal corrected by the scorer's
  // predicted delta (score_dynamics; the scorer must have a dynamics head), not the subgoal itself.
  // Costs, the heuristic and the goal test use the corrected pose; the action keeps its subgoal.
  bool use_dynamics = false;
  // Real-time A*'s guard against oscillation across replanning rounds: a generated state (not a
  // goal) within the goal tolerances of a pose the task has already acted from
  // (PlanningProblem::visited) has this added to its h once per such earlier visit. A greedy loop
  // can slide an object back and forth between two states, each plan's first step undoing the
  // last one's (suite task 168). 0, the default: off; 1 gained 2 of tasks 1–200 and lost 3 of
  // 201–300 (docs/planner.md), so the appendix's planner stands.
  double revisit_penalty = 0.0;
  std::uint64_t seed = 1;  // of the pruning draws
};

// Errors (named): budget not positive, max_expansions or max_depth < 1, tolerances, weight,
// penalty or temperature not positive or not finite.
[[nodiscard]] logs::Status check_planner_options(const PlannerOptions& options);

// Distance between two poses of `object` as the planner counts it: position error + weight ×
// rotation error (compare_object_poses: the primitive's symmetries).
[[nodiscard]] double pose_distance(const ObjectPrimitive& object, const Eigen::Isometry3d& X_WA,
                                   const Eigen::Isometry3d& X_WB, double rotation_weight);

// Whether X_WO is within the goal tolerances of X_Wg (over the primitive's symmetries).
[[nodiscard]] bool at_goal(const ObjectPrimitive& object, const Eigen::Isometry3d& X_WO,
                           const Eigen::Isometry3d& X_Wg, const PlannerOptions& options);

// A goal given for an object frame whose box has dimensions goal_dimensions, re-expressed for
// the perceived primitive's frame, whose axes perception labels in its own order: for cuboids the
// goal frame's axes permuted (and one turned, to stay a rotation) so that the perceived dimensions
// pair with the goal's nearest ones; cylinders keep theirs (O z is the axis in both).
[[nodiscard]] Eigen::Isometry3d goal_in_primitive_frame(const ObjectPrimitive& perceived,
                                                        const Eigen::Vector3d& goal_dimensions,
                                                        const Eigen::Isometry3d& X_WO_goal);

// The goal carried from one perception's axis labelling to the next by tracking instead of by the
// dimensions (which cannot tell two nearly equal sides apart): `R_W_tracked` is the previous
// perceived frame carried with the object through the skill, `tracked_dimensions` that frame's
// dimensions, `X_WO_goal_tracked` the goal expressed for it. The perceived frame's axes are paired
// with the tracked axes they lie along (a signed permutation S, det +1), and the goal becomes
// X_WO_goal_tracked · S. False (out untouched) for a cylinder, when some perceived axis is more
// than 30° from every tracked one (a turn the tracking did not see), or when S pairs the perceived
// dimensions with the tracked ones more than 1.5 cm worse in sum than the best pairing does.
[[nodiscard]] bool goal_in_tracked_frame(const ObjectPrimitive& perceived,
                                         const Eigen::Vector3d& tracked_dimensions,
                                         const Eigen::Matrix3d& R_W_tracked,
                                         const Eigen::Isometry3d& X_WO_goal_tracked,
                                         Eigen::Isometry3d& out);

struct PlanningProblem {
  ObjectPrimitive object;  // the perceived object, at its perceived pose
  std::vector<EnvironmentPlane> planes;
  std::vector<float> object_xyz, env_xyz;  // perceived points, world frame, interleaved
  Eigen::Isometry3d X_WO_goal = Eigen::Isometry3d::Identity();
  // Poses of the object's frame (in this primitive's axis labelling) that earlier skills of the
  // task started from, once per skill: PlannerOptions::revisit_penalty.
  std::vector<Eigen::Isometry3d> visited;
};

// One search node. The root (index 0) has parent −1 and no action.
struct PlanNode {
  int parent = -1;
  int depth = 0;
  PlannerAction action;
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
  double probability = 1.0;       // of the edge into this node
  double path_probability = 1.0;  // product of the edges' probabilities from the start
  double g = 0.0, h = 0.0;   // cost so far, heuristic
  bool expanded = false;
  bool goal = false;
  int candidates = 0;  // when expanded: actions generated (before pruning)
};

enum class PlanOutcome {
  kAtGoal,    // the start already satisfies the goal: nothing to do
  kFound,     // a path to the goal was generated
  kPartial,   // no path to the goal within the limits: the path to the best frontier state
  kNoAction,  // the start has no action at all
};
[[nodiscard]] const char* plan_outcome_name(PlanOutcome outcome);

struct PlanResult {
  PlanOutcome outcome = PlanOutcome::kNoAction;
  std::vector<int> path;        // node indices, the first action's node first
  std::vector<PlanNode> nodes;  // the whole tree, in generation order
  std::vector<int> expansion_order;
  int scored = 0;  // actions sent to the scorer
  bool budget_reached = false;
  std::string reason;  // for people: why it stopped
};

// Plans from problem.object's pose to problem.X_WO_goal. Expands, best f = g + h first (ties: the
// earlier generated), at most max_expansions states of depth < max_depth; each expansion asks the
// generator for the state's actions, scores the scored ones in one call, prunes each group to one
// drawn action, and stops after the expansion that generates a successor satisfying the goal (the
// path ends at the one of least f among them: the likeliest). Without a path to the
// goal the result is the path to the unexpanded generated state of least f (real-time A*'s
// commitment to the best frontier). Deterministic for a seed unless the budget runs out.
// Errors: bad options, non-finite problem poses, the generator's and the scorer's errors, a
// probability outside [0, 1] or not finite (named with the action's index).
[[nodiscard]] logs::Status plan(const PlanningProblem& problem, ActionGenerator& generator,
                                PreconditionScorer& scorer, const PlannerOptions& options,
                                PlanResult& out);

}  // namespace pivot
