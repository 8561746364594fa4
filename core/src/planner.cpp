// The greedy real-time A* of appendix C (planner.hpp).
#include "pivot/planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "pivot/hfvc_execution.hpp"
#include "pivot/parameter_encoding.hpp"

namespace pivot {

using logs::Status;

namespace {

bool finite_pose(const Eigen::Isometry3d& X) { return X.matrix().allFinite(); }

// The state's points: the problem's object points moved by X_WB · X_WAᵀ (A the start, B the state).
void move_points(const std::vector<float>& xyz, const Eigen::Isometry3d& X_WA,
                 const Eigen::Isometry3d& X_WB, std::vector<float>& out) {
  const Eigen::Isometry3d X = X_WB * X_WA.inverse();
  out.resize(xyz.size());
  for (std::size_t i = 0; i + 2 < xyz.size(); i += 3) {
    const Eigen::Vector3d p = X * Eigen::Vector3d(xyz[i], xyz[i + 1], xyz[i + 2]);
    for (int k = 0; k < 3; ++k) out[i + k] = static_cast<float>(p[k]);
  }
}

// One action per group, drawn ∝ exp(p / T); ungrouped actions all stay. Returns kept indices in
// their generation order.
std::vector<int> prune_groups(const std::vector<PlannerAction>& actions,
                              const std::vector<double>& p, const PlannerOptions& options,
                              std::mt19937_64& rng) {
  std::vector<int> kept;
  if (!options.prune_same_subgoal) {
    for (std::size_t i = 0; i < actions.size(); ++i) kept.push_back(static_cast<int>(i));
    return kept;
  }
  std::map<int, std::vector<int>> groups;  // ordered by group: draws happen in a fixed order
  for (std::size_t i = 0; i < actions.size(); ++i) {
    if (actions[i].group < 0)
      kept.push_back(static_cast<int>(i));
    else
      groups[actions[i].group].push_back(static_cast<int>(i));
  }
  for (const auto& [group, members] : groups) {
    double top = -1;
    for (int i : members) top = std::max(top, p[i]);
    std::vector<double> w;
    for (int i : members) w.push_back(std::exp((p[i] - top) / options.softmax_temperature));
    std::discrete_distribution<int> draw(w.begin(), w.end());
    kept.push_back(members[draw(rng)]);
  }
  std::sort(kept.begin(), kept.end());
  return kept;
}

// How far the object at X_WO leaves a floor patch, as the largest share of its extent along one
// of the patch's axes that lies beyond the patch's edge (0: all over it).
double floor_overhang(const ObjectPrimitive& object, const Eigen::Isometry3d& X_WO,
                      std::span<const EnvironmentPlane> planes) {
  ObjectPrimitive at = object;
  at.X_WO = X_WO;
  double least = 0.0;  // over the floor patches: the one the object rests on best
  bool first = true;
  for (const EnvironmentPlane& p : planes) {
    if (p.role != PlaneRole::kFloor) continue;
    const Eigen::Vector3d r = X_WO.translation() - p.centre_W;
    double worst = 0.0;
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d axis = k == 0 ? p.axis_u_W : p.axis_v_W;
      const double half = primitive_half_extent(at, axis);
      if (!(half > 0)) continue;
      const double beyond = std::abs(r.dot(axis)) + half - p.half_size(k);
      worst = std::max(worst, beyond / (2 * half));
    }
    least = first ? worst : std::min(least, worst);
    first = false;
  }
  return least;
}

// Whether a wall stands along the edge of a floor patch that leaves it at p_W_edge in the outward
// direction d_W: a side or back wall facing back into the patch whose plane passes within 3 cm of
// the edge (the middle divider does not close an edge).
bool edge_walled(const Eigen::Vector3d& p_W_edge, const Eigen::Vector3d& d_W,
                 std::span<const EnvironmentPlane> planes) {
  for (const EnvironmentPlane& w : planes) {
    if (w.role == PlaneRole::kFloor || w.role == PlaneRole::kMiddleWall) continue;
    if (w.normal_W.dot(d_W) > -0.9) continue;
    if (std::abs(w.normal_W.dot(p_W_edge) - w.offset) < 0.03) return true;
  }
  return false;
}

}  // namespace

double open_edge_clearance(const ObjectPrimitive& object, const Eigen::Isometry3d& X_WO,
                           std::span<const EnvironmentPlane> planes) {
  ObjectPrimitive at = object;
  at.X_WO = X_WO;
  double best = -std::numeric_limits<double>::infinity();  // over the floor patches
  bool any = false;
  for (const EnvironmentPlane& p : planes) {
    if (p.role != PlaneRole::kFloor) continue;
    any = true;
    const Eigen::Vector3d r = X_WO.translation() - p.centre_W;
    double least = std::numeric_limits<double>::infinity();  // over its open edges
    for (int k = 0; k < 2; ++k) {
      const Eigen::Vector3d axis = k == 0 ? p.axis_u_W : p.axis_v_W;
      const double half = primitive_half_extent(at, axis);
      for (const double sign : {-1.0, 1.0}) {
        const Eigen::Vector3d d = sign * axis;
        if (edge_walled(p.centre_W + p.half_size(k) * d, d, planes)) continue;
        least = std::min(least, p.half_size(k) - (r.dot(d) + half));
      }
    }
    best = std::max(best, least);
  }
  return any ? best : std::numeric_limits<double>::infinity();
}

Status FeasibleScorer::score(const PlanningScene&, std::span<const PlannerAction> actions,
                             std::span<double> probabilities) {
  if (actions.size() != probabilities.size())
    return Status::error("feasible scorer: " + std::to_string(actions.size()) + " actions but " +
                         std::to_string(probabilities.size()) + " outputs");
  std::fill(probabilities.begin(), probabilities.end(), 1.0);
  return Status::ok();
}

void HfvcActionGenerator::set_execution(const ExecutionOptions& options, double mass) {
  execution_ = options;
  mass_ = mass;
  synthesizer_.reset();
}

Status HfvcActionGenerator::actions(const ObjectPrimitive& state,
                                    std::span<const EnvironmentPlane> planes, int depth,
                                    std::vector<PlannerAction>& out) {
  out.clear();
  std::vector<Subgoal> subgoals;
  if (Status s = generate_subgoals(state, planes, {}, subgoals); !s.is_ok())
    return s.with_context("HFVC subgoals");
  Subgoal to_goal;
  if (has_goal_ && goal_subgoal(state, X_WO_goal_, planes, {}, goal_options_, to_goal))
    subgoals.push_back(to_goal);
  if (has_goal_ && goal_topples_)
    goal_topple_subgoals(state, X_WO_goal_, planes, {}, goal_options_, subgoals);
  std::vector<HfvcParameter> parameters;
  if (Status s = parameters_for_subgoals(state, planes, subgoals, parameters); !s.is_ok())
    return s.with_context("HFVC parameters");
  if (!synthesizer_) synthesizer_ = std::make_shared<HfvcSynthesizer>(execution_.hfvc);
  for (const HfvcParameter& parameter : parameters) {
    const int slot = parameter.subgoal.slot;
    if (slot != kGoalSubgoalSlot && slot != kGoalToppleSlot &&
        (floor_overhang(state, parameter.subgoal.X_WO, planes) > overhang_limit_ ||
         (parameter.motion == MotionType::kTopple &&
          open_edge_clearance(state, parameter.subgoal.X_WO, planes) < topple_edge_margin_)))
      continue;
    if (!approach_obstruction(state, planes, parameter, hand_radius_, hand_patch_half_size_,
                              execution_)
             .empty() ||
        ((depth == 0 || goal_directed_slot(slot)) &&
         !start_balance_obstruction(state, mass_, planes, parameter, hand_patch_half_size_,
                                    execution_, *synthesizer_)
              .empty()))
      continue;
    PlannerAction a;
    a.kind = ActionKind::kHfvc;
    a.hfvc = parameter;
    a.X_WO_next = parameter.subgoal.X_WO;
    a.group = parameter.subgoal.slot;
    out.push_back(a);
  }
  return Status::ok();
}

Status check_planner_options(const PlannerOptions& o) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  if (!positive(o.budget)) return Status::error("planner: budget must be positive seconds");
  if (o.max_expansions < 1) return Status::error("planner: max_expansions must be at least 1");
  if (o.max_depth < 1) return Status::error("planner: max_depth must be at least 1");
  if (!positive(o.position_tolerance) || !positive(o.rotation_tolerance))
    return Status::error("planner: goal tolerances must be positive");
  if (!(std::isfinite(o.rotation_weight) && o.rotation_weight >= 0))
    return Status::error("planner: rotation_weight must be finite and not negative");
  if (!(std::isfinite(o.failure_penalty) && o.failure_penalty >= 0))
    return Status::error("planner: failure_penalty must be finite and not negative");
  if (!(std::isfinite(o.revisit_penalty) && o.revisit_penalty >= 0))
    return Status::error("planner: revisit_penalty must be finite and not negative");
  if (!(std::isfinite(o.path_cost_weight) && o.path_cost_weight >= 0))
    return Status::error("planner: path_cost_weight must be finite and not negative");
  if (!positive(o.softmax_temperature))
    return Status::error("planner: softmax_temperature must be positive");
  if (!(o.min_goal_probability >= 0 && o.min_goal_probability <= 1))
    return Status::error("planner: min_goal_probability must be in [0, 1]");
  return Status::ok();
}

double pose_distance(const ObjectPrimitive& object, const Eigen::Isometry3d& X_WA,
                     const Eigen::Isometry3d& X_WB, double rotation_weight) {
  const PoseComparison c = compare_object_poses(object, X_WA, X_WB);
  return c.position_error + rotation_weight * c.rotation_error;
}

bool at_goal(const ObjectPrimitive& object, const Eigen::Isometry3d& X_WO,
             const Eigen::Isometry3d& X_Wg, const PlannerOptions& options) {
  const PoseComparison c = compare_object_poses(object, X_WO, X_Wg);
  return c.position_error <= options.position_tolerance &&
         c.rotation_error <= options.rotation_tolerance;
}

Eigen::Isometry3d goal_in_primitive_frame(const ObjectPrimitive& perceived,
                                          const Eigen::Vector3d& goal_dimensions,
                                          const Eigen::Isometry3d& X_WO_goal) {
  if (perceived.type != PrimitiveType::kCuboid) return X_WO_goal;
  // Perceived axis i is the goal frame's axis perm[i]: the permutation pairing the dimensions best.
  std::array<int, 3> perm{0, 1, 2}, best = perm;
  double least = 1e300;
  do {
    double cost = 0;
    for (int i = 0; i < 3; ++i)
      cost += std::abs(perceived.dimensions[i] - goal_dimensions[perm[i]]);
    if (cost < least - 1e-12) least = cost, best = perm;
  } while (std::next_permutation(perm.begin(), perm.end()));
  Eigen::Matrix3d P =
      Eigen::Matrix3d::Zero();  // columns: the goal-frame axis of each perceived axis
  for (int i = 0; i < 3; ++i) P(best[i], i) = 1;
  if (P.determinant() < 0) P.col(2) *= -1;
  Eigen::Isometry3d X = X_WO_goal;
  X.linear() = X_WO_goal.linear() * P;
  return X;
}

bool goal_in_tracked_frame(const ObjectPrimitive& perceived,
                           const Eigen::Vector3d& tracked_dimensions,
                           const Eigen::Matrix3d& R_W_tracked,
                           const Eigen::Isometry3d& X_WO_goal_tracked, Eigen::Isometry3d& out) {
  if (perceived.type != PrimitiveType::kCuboid) return false;
  if (!R_W_tracked.allFinite() || !X_WO_goal_tracked.matrix().allFinite() ||
      !tracked_dimensions.allFinite())
    return false;
  // Column i: perceived axis i in the tracked frame, rounded to the tracked axis it lies along.
  const Eigen::Matrix3d M = R_W_tracked.transpose() * perceived.X_WO.linear();
  Eigen::Matrix3d S = Eigen::Matrix3d::Zero();
  std::array<bool, 3> used{false, false, false};
  Eigen::Vector3d paired;  // the tracked dimension of each perceived axis
  for (int i = 0; i < 3; ++i) {
    int k = 0;
    const double c = M.col(i).cwiseAbs().maxCoeff(&k);
    if (c < std::cos(M_PI / 6) || used[k]) return false;
    used[k] = true;
    S(k, i) = M(k, i) > 0 ? 1 : -1;
    paired[i] = tracked_dimensions[k];
  }
  if (S.determinant() < 0) return false;
  double best = 1e300;
  std::array<int, 3> perm{0, 1, 2};
  do {
    double cost = 0;
    for (int i = 0; i < 3; ++i)
      cost += std::abs(perceived.dimensions[i] - tracked_dimensions[perm[i]]);
    best = std::min(best, cost);
  } while (std::next_permutation(perm.begin(), perm.end()));
  if ((perceived.dimensions - paired).cwiseAbs().sum() > best + 0.015) return false;
  out = X_WO_goal_tracked;
  out.linear() = X_WO_goal_tracked.linear() * S;
  return true;
}

const char* plan_outcome_name(PlanOutcome outcome) {
  switch (outcome) {
    case PlanOutcome::kAtGoal:
      return "at goal";
    case PlanOutcome::kFound:
      return "found";
    case PlanOutcome::kPartial:
      return "partial";
    case PlanOutcome::kNoAction:
      return "no action";
  }
  return "?";
}

Status PreconditionScorer::score_dynamics(const PlanningScene&, std::span<const PlannerAction>,
                                          std::span<double>, std::span<std::array<double, 3>>) {
  return Status::error("scorer " + name() + " has no dynamics head");
}

Eigen::Isometry3d apply_planar_delta(const Eigen::Isometry3d& X_WG,
                                     const std::array<double, 3>& delta) {
  Eigen::Isometry3d X = X_WG;
  X.linear() =
      Eigen::AngleAxisd(delta[2], Eigen::Vector3d::UnitZ()).toRotationMatrix() * X_WG.linear();
  X.translation() += Eigen::Vector3d(delta[0], delta[1], 0.0);
  return X;
}

Status plan(const PlanningProblem& problem, ActionGenerator& generator, PreconditionScorer& scorer,
            const PlannerOptions& options, PlanResult& out) {
  out = PlanResult{};
  if (Status s = check_planner_options(options); !s.is_ok()) return s;
  if (options.use_dynamics && !scorer.has_dynamics())
    return Status::error("planner: use_dynamics needs a scorer with a dynamics head (" +
                         scorer.name() + " has none)");
  if (!finite_pose(problem.object.X_WO))
    return Status::error("planner: the start pose is not finite");
  if (!finite_pose(problem.X_WO_goal)) return Status::error("planner: the goal pose is not finite");
  for (std::size_t i = 0; i < problem.visited.size(); ++i)
    if (!finite_pose(problem.visited[i]))
      return Status::error("planner: visited pose " + std::to_string(i) + " is not finite");
  if (problem.object_xyz.size() % 3 != 0 || problem.env_xyz.size() % 3 != 0)
    return Status::error("planner: point arrays must hold x, y, z triples");
  const auto t0 = std::chrono::steady_clock::now();
  const auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  const Eigen::Isometry3d& X_Wg = problem.X_WO_goal;
  const ObjectPrimitive& object = problem.object;

  PlanNode root;
  root.X_WO = object.X_WO;
  root.h = pose_distance(object, root.X_WO, X_Wg, options.rotation_weight);
  root.goal = at_goal(object, root.X_WO, X_Wg, options);
  out.nodes.push_back(root);
  if (root.goal) {
    out.outcome = PlanOutcome::kAtGoal;
    out.reason = "the start satisfies the goal";
    return Status::ok();
  }

  std::mt19937_64 rng(options.seed);
  std::vector<PlannerAction> actions;
  std::vector<PlannerAction> to_score;
  std::vector<int> score_index;
  std::vector<double> p, scored_p;
  std::vector<std::array<double, 3>> delta, scored_delta;
  std::vector<float> state_xyz;
  int found = -1;
  const auto f = [&](int i) {
    return options.path_cost_weight * out.nodes[i].g + out.nodes[i].h;
  };
  while (static_cast<int>(out.expansion_order.size()) < options.max_expansions) {
    // Best f among unexpanded states that may still grow (ties: generation order).
    int best = -1;
    for (std::size_t i = 0; i < out.nodes.size(); ++i) {
      const PlanNode& n = out.nodes[i];
      if (n.expanded || n.goal || n.depth >= options.max_depth) continue;
      if (best < 0 || f(static_cast<int>(i)) < f(best)) best = static_cast<int>(i);
    }
    if (best < 0) break;
    if (elapsed() >= options.budget) {
      out.budget_reached = true;
      break;
    }
    out.nodes[best].expanded = true;
    out.expansion_order.push_back(best);
    const PlanNode node = out.nodes[best];

    // The state: the primitive and its points at the node's pose.
    ObjectPrimitive state = object;
    state.X_WO = node.X_WO;
    if (Status s = generator.actions(state, problem.planes, node.depth, actions); !s.is_ok())
      return s.with_context("planner: expanding state " + std::to_string(best));
    out.nodes[best].candidates = static_cast<int>(actions.size());
    if (actions.empty()) continue;
    move_points(problem.object_xyz, object.X_WO, node.X_WO, state_xyz);
    const Eigen::Vector3d p_W_centroid = centroid_of_points(state_xyz);

    // One scorer call with every scored action of the state.
    p.assign(actions.size(), 0.0);
    delta.assign(actions.size(), {0.0, 0.0, 0.0});
    to_score.clear();
    score_index.clear();
    for (std::size_t i = 0; i < actions.size(); ++i) {
      PlannerAction& a = actions[i];
      if (!finite_pose(a.X_WO_next))
        return Status::error("planner: action " + std::to_string(i) +
                             "'s successor pose is not finite");
      if (!a.scored) {
        p[i] = a.fixed_probability;
        continue;
      }
      if (a.kind == ActionKind::kHfvc) a.q = encode_parameter(state, a.hfvc, p_W_centroid);
      to_score.push_back(a);
      score_index.push_back(static_cast<int>(i));
    }
    if (!to_score.empty()) {
      scored_p.assign(to_score.size(), 0.0);
      const PlanningScene scene{state, problem.planes, state_xyz, problem.env_xyz, p_W_centroid};
      Status s;
      if (options.use_dynamics) {
        scored_delta.assign(to_score.size(), {0.0, 0.0, 0.0});
        s = scorer.score_dynamics(scene, to_score, scored_p, scored_delta);
      } else {
        s = scorer.score(scene, to_score, scored_p);
      }
      if (!s.is_ok())
        return s.with_context("planner: scoring state " + std::to_string(best) + " (" +
                              scorer.name() + ")");
      out.scored += static_cast<int>(to_score.size());
      for (std::size_t j = 0; j < to_score.size(); ++j) {
        p[score_index[j]] = scored_p[j];
        if (!options.use_dynamics || to_score[j].kind != ActionKind::kHfvc) continue;
        for (double v : scored_delta[j])
          if (!std::isfinite(v))
            return Status::error("planner: action " + std::to_string(score_index[j]) +
                                 " of state " + std::to_string(best) +
                                 " has a non-finite predicted delta");
        delta[score_index[j]] = scored_delta[j];
      }
    }
    for (std::size_t i = 0; i < actions.size(); ++i)
      if (!(std::isfinite(p[i]) && p[i] >= 0 && p[i] <= 1))
        return Status::error("planner: action " + std::to_string(i) + " of state " +
                             std::to_string(best) + " has probability " + std::to_string(p[i]) +
                             ", not in [0, 1]");

    // Successors of the kept actions; stop when one reaches the goal (the likeliest of them:
    // least f = g + (1 − p)·penalty).
    for (int i : prune_groups(actions, p, options, rng)) {
      PlanNode child;
      child.parent = best;
      child.depth = node.depth + 1;
      child.action = actions[i];
      child.X_WO = options.use_dynamics ? apply_planar_delta(actions[i].X_WO_next, delta[i])
                                        : actions[i].X_WO_next;
      child.probability = p[i];
      child.path_probability = node.path_probability * p[i];
      const double q = options.path_probability ? child.path_probability : p[i];
      child.g = node.g + pose_distance(object, node.X_WO, child.X_WO, options.rotation_weight);
      child.h = q * pose_distance(object, child.X_WO, X_Wg, options.rotation_weight) +
                (1 - q) * options.failure_penalty;
      child.goal = at_goal(object, child.X_WO, X_Wg, options);
      if (!child.goal && options.revisit_penalty > 0)
        for (const Eigen::Isometry3d& X_WV : problem.visited)
          if (at_goal(object, child.X_WO, X_WV, options)) child.h += options.revisit_penalty;
      out.nodes.push_back(child);
      const int k = static_cast<int>(out.nodes.size()) - 1;
      if (child.goal && q >= options.min_goal_probability &&
          (found < 0 || f(k) < f(found)))
        found = k;
    }
    if (found >= 0) break;
  }

  int end = found;
  if (end < 0) {
    // The unexpanded generated state of least f; else the expanded one of least f.
    for (int pass = 0; pass < 2 && end < 0; ++pass)
      for (std::size_t i = 1; i < out.nodes.size(); ++i) {
        const PlanNode& n = out.nodes[i];
        if (pass == 0 && n.expanded) continue;
        if (end < 0 || f(static_cast<int>(i)) < f(end)) end = static_cast<int>(i);
      }
  }
  if (end < 0) {
    out.outcome = PlanOutcome::kNoAction;
    out.reason = "no action from the start state";
    return Status::ok();
  }
  for (int i = end; i > 0; i = out.nodes[i].parent) out.path.push_back(i);
  std::reverse(out.path.begin(), out.path.end());
  out.outcome = found >= 0 ? PlanOutcome::kFound : PlanOutcome::kPartial;
  out.reason = found >= 0 ? "a path to the goal"
               : out.budget_reached
                   ? "planning budget spent; the best frontier state"
                   : "no path to the goal within " + std::to_string(options.max_expansions) +
                         " expansions and depth " + std::to_string(options.max_depth) +
                         "; the best frontier state";
  return Status::ok();
}

}  // namespace pivot
