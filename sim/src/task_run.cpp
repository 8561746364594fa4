// The closed task loop (task.hpp): perceive, plan, execute the first skill, repeat.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <random>

#include "foxglove/SceneUpdate.pb.h"
#include "observation_internal.hpp"
#include "pivot/PlanningRound.pb.h"
#include "pivot/foxglove_convert.hpp"
#include "pivot/logs/recorder.hpp"
#include "pivot/perception_log.hpp"
#include "pivot/pick_place.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/estimated_scorer.hpp"
#include "pivot/sim/physics_log.hpp"
#include "pivot/sim/pick_place.hpp"
#include "pivot/sim/png.hpp"
#include "pivot/sim/render.hpp"
#include "pivot/sim/scene_log.hpp"
#include "pivot/sim/skill_log.hpp"
#include "pivot/sim/skill_robot.hpp"
#include "pivot/sim/task.hpp"
#include "task_internal.hpp"
#include "task_memory.hpp"

namespace pivot::sim {

namespace {

using internal::mix_seed;

using Eigen::Vector3d;

// What the robot knows at the start of a round.
struct Perceived {
  ObjectPrimitive object;
  std::vector<EnvironmentPlane> planes;
  std::vector<float> object_xyz, env_xyz;
  SceneCapture capture;
  bool perceived = false;  // perception ran (not --truth): `perception` holds its result
  PerceptionResult perception;
};

// The contact engine's compliance can leave the object up to about a millimetre inside a board,
// deeper than a scene allows (0.5 mm): move it out along the boards it is inside before capturing.
void lift_out_of_boards(Scene& scene) {
  SceneObject& object = scene.objects[0];
  if (object.shape == ObjectShape::kCylinder) {
    // Turned about its own axis (a symmetry) so that its bounding box, which scenes check, stands
    // level: O x horizontal. Otherwise a lying can's box dips into the floor it rests on.
    const Eigen::Matrix3d R = object.X_WO.linear();
    const Vector3d u = R.transpose() * Vector3d::UnitZ();
    if (std::hypot(u.x(), u.y()) > 1e-9)
      object.X_WO.linear() =
          R * Eigen::AngleAxisd(std::atan2(-u.x(), u.y()), Vector3d::UnitZ()).toRotationMatrix();
  }
  ObjectPrimitive o = true_primitive(scene.objects[0]);
  for (int pass = 0; pass < 4 && !validate_scene(scene).is_ok(); ++pass)
    for (const EnvironmentPlane& p : shelf_planes(scene.shelf)) {
      const Vector3d c = scene.objects[0].X_WO.translation();
      const double depth = p.offset + primitive_half_extent(o, p.normal_W) - p.normal_W.dot(c);
      if (depth > 0 && depth < 0.005 && plane_patch_contains(p, c, o)) {
        scene.objects[0].X_WO.translation() += (depth + 0.0002) * p.normal_W;
        o.X_WO = scene.objects[0].X_WO;
      }
    }
}

// The robot lets go after each skill: the object settles for `seconds` under gravity alone (it
// finishes a fall, drops from a hand that stopped holding it, stops leaning on a fingertip), and
// that resting pose is the next round's truth.
Status settle_object(Scene& scene, double seconds) {
  Scene world = scene;
  world.robot.urdf.clear();
  PhysicsModel model;
  PIVOT_RETURN_IF_ERROR(build_physics_model(world, skill_physics_options(), nullptr,
                                            Eigen::Isometry3d::Identity(), model));
  PhysicsData data(model);
  while (data.time < seconds) PIVOT_RETURN_IF_ERROR(step(model, data));
  const RigidBody& body = model.bodies()[0];
  scene.objects[0].X_WO = data.X_WB[0] * model.geometries()[body.geometry].X_BG;
  return Status::ok();
}

// Captures and perceives the scene (or takes its truth); `failure` says why it could not.
void perceive_round(const Scene& scene, bool truth, std::uint64_t seed, Perceived& out,
                    std::string& failure) {
  Scene noisy = scene;
  noisy.seed = seed;  // a fresh draw of the cameras' noise each round
  CaptureOptions capture;
  capture.validate = false;  // a state of the contact engine, not a scene file
  if (Status s = capture_scene(noisy, capture, out.capture); !s.is_ok()) {
    failure = "capture: " + s.message();
    return;
  }
  internal::ModelObservation seen;
  // The loop's world holds the task's one object: a second cluster is a piece of it.
  failure = internal::observe_for_model(scene, out.capture, truth, 1024, 2048, seed, seen,
                                        scene.objects.size() == 1);
  if (!failure.empty()) {
    if (failure.rfind("perception: ", 0) != 0) failure = "perception: " + failure;
    return;
  }
  out.object = std::move(seen.object);
  out.planes = std::move(seen.planes);
  out.object_xyz = std::move(seen.object_xyz);
  out.env_xyz = std::move(seen.env_xyz);
  out.perceived = seen.perceived;
  out.perception = std::move(seen.perception);
  if (!out.object.dimensions.allFinite() || !(out.object.dimensions.minCoeff() > 0) ||
      !out.object.X_WO.matrix().allFinite()) {
    char m[160];
    std::snprintf(m, sizeof m, "perception: a degenerate primitive (dimensions %.4f %.4f %.4f m)",
                  out.object.dimensions.x(), out.object.dimensions.y(), out.object.dimensions.z());
    failure = m;
    return;
  }
}

// The actions of a state: HFVC parameters (at the perceived state, depth 0, and for the
// goal-directed subgoal at every depth, only those whose approach start the arm reaches from its
// home configuration; at depth 0 not one that failed to move the object from here) and
// pick-and-place parameters (one per placement: the first grasp, in generation order, that the arm
// reaches at the pick, the place and on the carry, and whose path was not found blocked before),
// each group of them reaching one successor.
class TaskActions final : public ActionGenerator {
 public:
  TaskActions(const Scene& scene, const TaskRunOptions& o, const Eigen::Isometry3d* X_WO_goal)
      : scene_(scene),
        hfvc_(o.mode != PlannerMode::kOnlyPickPlace),
        pick_place_(o.pick_place || o.mode == PlannerMode::kOnlyPickPlace),
        pick_place_probability_(o.pick_place_probability),
        base_(0.5 * skill_fingertip().box_size.z(),
              0.5 * skill_fingertip().box_size.head<2>().minCoeff()) {
    base_.set_execution(o.execution, scene.objects.empty() ? 0.3 : scene.objects[0].mass);
    base_.set_overhang_limit(o.overhang_limit);
    base_.set_topple_edge_margin(o.topple_edge_margin);
    base_.set_goal_topples(o.goal_topples);
    if (X_WO_goal) base_.set_goal(*X_WO_goal);
    aim_ = X_WO_goal != nullptr;
    pick_options_.grid_spacing = o.pick_place_grid;
    pick_options_.carry_checks = 1;
  }
  void set_goal(const Eigen::Isometry3d& X_Wg) {
    X_Wg_ = X_Wg;
    if (aim_) base_.set_goal(X_Wg);
  }
  // The pick-and-place parameters generated for the states so far (PlannerAction::pick_place).
  [[nodiscard]] const std::vector<PickPlaceParameter>& pick_places() const { return pick_places_; }
  void clear() { pick_places_.clear(); }
  // An HFVC parameter that did not move the object from here: its contact point and subgoal, in W.
  void remember_failure(const Vector3d& p_W, const Eigen::Isometry3d& X_WG) {
    failed_.push_back({p_W, X_WG});
  }
  // A pick-and-place that failed: its grasp pose at the pick and its placement, in W; blocked when
  // the arm's dry runs found its path blocked before anything moved.
  void remember_pick_place_failure(const Eigen::Isometry3d& X_WG_pick,
                                   const Eigen::Isometry3d& X_WO_place, bool blocked) {
    failed_pick_places_.push_back({X_WG_pick, X_WO_place, blocked});
  }

  Status actions(const ObjectPrimitive& state, std::span<const EnvironmentPlane> planes, int depth,
                 std::vector<PlannerAction>& out) override {
    out.clear();
    if (hfvc_) PIVOT_RETURN_IF_ERROR(hfvc_actions(state, planes, depth, out));
    if (pick_place_) PIVOT_RETURN_IF_ERROR(pick_place_actions(state, planes, out));
    return Status::ok();
  }

 private:
  Status hfvc_actions(const ObjectPrimitive& state, std::span<const EnvironmentPlane> planes,
                      int depth, std::vector<PlannerAction>& out) {
    std::vector<PlannerAction> hfvc;
    PIVOT_RETURN_IF_ERROR(base_.actions(state, planes, depth, hfvc));
    if (hfvc.empty()) return Status::ok();
    std::unique_ptr<SimSkillRobot> robot;
    PIVOT_RETURN_IF_ERROR(SimSkillRobot::create(scene_, {}, robot));
    for (const PlannerAction& a : hfvc) {
      if (depth > 0 && !goal_directed_slot(a.hfvc.subgoal.slot)) {
        out.push_back(a);
        continue;
      }
      if (depth == 0 && failed_before(state, a)) continue;
      const Vector3d n_W = state.X_WO.linear() * a.hfvc.contact.n_O;
      const Vector3d p_start = state.X_WO * a.hfvc.contact.p_OC +
                               n_W * (robot->hand_radius() + ExecutionOptions{}.standoff);
      if (robot->place_hand(p_start, -n_W).is_ok()) out.push_back(a);
    }
    return Status::ok();
  }

  Status pick_place_actions(const ObjectPrimitive& state, std::span<const EnvironmentPlane> planes,
                            std::vector<PlannerAction>& out) {
    std::vector<Grasp> grasps;
    PIVOT_RETURN_IF_ERROR(generate_grasps(state, planes, pick_options_, grasps));
    if (grasps.empty()) return Status::ok();  // the common case: nothing fits the hand
    PickPlaceOptions o = pick_options_;
    o.extra_placements = {X_Wg_};  // the goal itself, where the object fits there
    o.one_grasp_per_placement = true;
    if (!failed_pick_places_.empty())
      o.exclude = [&](const Eigen::Isometry3d& X_WG, const Eigen::Isometry3d& X_WO_place) {
        for (const FailedPickPlace& f : failed_pick_places_)
          if (f.blocked && near_pose(X_WG, f.X_WG_pick) &&
              same_placement(state, X_WO_place, f.X_WO_place))
            return true;
        return false;
      };
    std::vector<PickPlaceParameter> parameters;
    PIVOT_RETURN_IF_ERROR(generate_pick_place_parameters(
        state, planes, o, pick_place_reachability(scene_, state), parameters));
    for (const PickPlaceParameter& p : parameters) {
      PlannerAction a;
      a.kind = ActionKind::kPickPlace;
      a.pick_place = static_cast<int>(pick_places_.size());
      a.X_WO_next = p.X_WO_place;
      a.group = 1000 + p.placement_index;
      a.scored = false;
      a.fixed_probability = pick_place_probability_;
      for (const FailedPickPlace& f : failed_pick_places_)
        if (same_placement(state, p.X_WO_place, f.X_WO_place)) a.fixed_probability *= 0.5;
      pick_places_.push_back(p);
      out.push_back(a);
    }
    return Status::ok();
  }

  bool failed_before(const ObjectPrimitive& state, const PlannerAction& a) const {
    const Vector3d p_W = state.X_WO * a.hfvc.contact.p_OC;
    for (const auto& [p_failed, X_failed] : failed_) {
      if ((p_W - p_failed).norm() > 0.01) continue;
      const PoseComparison c = compare_object_poses(state, a.hfvc.subgoal.X_WO, X_failed);
      if (c.position_error <= 0.01 && c.rotation_error <= 10 * M_PI / 180) return true;
    }
    return false;
  }

  static bool near_pose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
    return (a.translation() - b.translation()).norm() <= 0.01 &&
           Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle() <= 10 * M_PI / 180;
  }
  static bool same_placement(const ObjectPrimitive& object, const Eigen::Isometry3d& a,
                             const Eigen::Isometry3d& b) {
    if ((a.translation() - b.translation()).norm() > 0.01) return false;  // before the ADD's cost
    const PoseComparison c = compare_object_poses(object, a, b);
    return c.rotation_error <= 10 * M_PI / 180;
  }

  struct FailedPickPlace {
    Eigen::Isometry3d X_WG_pick, X_WO_place;
    bool blocked;
  };
  const Scene& scene_;
  std::vector<std::pair<Vector3d, Eigen::Isometry3d>> failed_;
  std::vector<FailedPickPlace> failed_pick_places_;
  bool hfvc_, pick_place_;
  double pick_place_probability_;
  bool aim_ = false;
  HfvcActionGenerator base_;
  PickPlaceOptions pick_options_;
  Eigen::Isometry3d X_Wg_ = Eigen::Isometry3d::Identity();
  std::vector<PickPlaceParameter> pick_places_;
};

std::string action_name(const PlannerAction& a) {
  return a.kind == ActionKind::kHfvc ? parameter_type_name(a.hfvc) : "pick-place";
}

std::string round_line(int round, const PlanResult& plan, std::size_t pick_places) {
  char head[128];
  std::snprintf(
      head, sizeof head, "round %d: plan %s, %zu expansions, %d scored, %zu pick-and-place", round,
      plan_outcome_name(plan.outcome), plan.expansion_order.size(), plan.scored, pick_places);
  std::string line = head;
  for (std::size_t k = 0; k < plan.path.size(); ++k) {
    const PlanNode& n = plan.nodes[plan.path[k]];
    char step[96];
    std::snprintf(step, sizeof step, "%s%s (p %.2f)", k == 0 ? ": " : " -> ",
                  action_name(n.action).c_str(), n.probability);
    line += step;
  }
  return line;
}

Status log_round(logs::Recorder& rec, int round, const TaskRunOptions& o, const std::string& scorer,
                 const Perceived& seen, const Eigen::Isometry3d& X_goal, const PlanResult& plan,
                 std::uint64_t t) {
  pivot::PlanningRound m;
  set_timestamp(m.mutable_timestamp(), t);
  m.set_round(round);
  m.set_mode(planner_mode_name(o.mode));
  m.set_scorer(scorer);
  m.set_outcome(plan_outcome_name(plan.outcome));
  m.set_reason(plan.reason);
  set_pose(m.mutable_start_pose(), seen.object.X_WO);
  set_pose(m.mutable_goal_pose(), X_goal);
  for (const PlanNode& n : plan.nodes) {
    auto* node = m.add_nodes();
    node->set_parent(n.parent);
    node->set_depth(n.depth);
    set_pose(node->mutable_pose(), n.X_WO);
    node->set_probability(n.probability);
    node->set_cost(n.g);
    node->set_heuristic(n.h);
    node->set_expanded(n.expanded);
    node->set_goal(n.goal);
    if (n.parent >= 0) node->set_action(action_name(n.action));
    node->set_subgoal_slot(
        n.parent >= 0 && n.action.kind == ActionKind::kHfvc ? n.action.hfvc.subgoal.slot : -1);
    node->set_candidates(n.candidates);
  }
  for (int i : plan.expansion_order) m.add_expansion_order(i);
  for (int i : plan.path) m.add_path(i);
  m.set_scored(plan.scored);
  PIVOT_RETURN_IF_ERROR(rec.write("/task/plan", m, t));
  // The tree as scene entities: the goal (green), the plan's subgoals (blue), every edge a line
  // coloured by its probability (red 0 to white 1).
  foxglove::SceneUpdate u;
  add_primitive(add_entity(u, "goal", t), seen.object, X_goal, 0.2, 0.8, 0.3, 0.35);
  for (std::size_t k = 0; k < plan.path.size(); ++k)
    add_primitive(add_entity(u, "plan_" + std::to_string(k), t), seen.object,
                  plan.nodes[plan.path[k]].X_WO, 0.2, 0.4, 0.9, 0.3);
  foxglove::SceneEntity* tree = add_entity(u, "tree", t);
  for (std::size_t i = 1; i < plan.nodes.size(); ++i) {
    const PlanNode& n = plan.nodes[i];
    auto* line = tree->add_lines();
    line->set_type(foxglove::LinePrimitive::LINE_LIST);
    line->set_thickness(2);
    line->set_scale_invariant(true);
    for (const Vector3d p : {plan.nodes[n.parent].X_WO.translation(), n.X_WO.translation()}) {
      auto* q = line->add_points();
      q->set_x(p.x()), q->set_y(p.y()), q->set_z(p.z());
    }
    set_colour(line->mutable_color(), 1, n.probability, n.probability, 1);
  }
  return rec.write("/task/tree", u, t);
}

Status write_round_image(const Scene& scene, const Perceived& seen, const Eigen::Isometry3d& X_goal,
                         const PlanResult& plan, const std::string& dir, int round,
                         std::vector<std::string>& images) {
  if (scene.cameras.empty()) return Status::ok();
  MarkerList markers;
  markers.add_box(X_goal, seen.object.dimensions, Rgba{0.2f, 0.85f, 0.3f, 1.0f});
  for (int i : plan.path)
    markers.add_box(plan.nodes[i].X_WO, seen.object.dimensions, Rgba{0.25f, 0.45f, 0.95f, 1.0f});
  if (!plan.path.empty()) {
    const PlannerAction& a = plan.nodes[plan.path.front()].action;
    if (a.kind == ActionKind::kHfvc)
      markers.add_sphere(seen.object.X_WO * a.hfvc.contact.p_OC, 0.006,
                         Rgba{0.95f, 0.2f, 0.2f, 1.0f});
  }
  std::vector<RgbaImage> rendered;
  PIVOT_RETURN_IF_ERROR(render_debug_images(scene, seen.capture, rendered, &markers));
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/round_" + std::to_string(round) + ".png";
  PIVOT_RETURN_IF_ERROR(write_png(path, rendered.front()));
  images.push_back(path);
  return Status::ok();
}

// Executes one HFVC action planned on `believed` (the robot's model of the object) in `scene`,
// carrying the object's true end pose back into the scene.
// Executes one pick-and-place parameter planned on `believed` in `scene` and logs its result.
Status execute_pick_place_action(Scene& scene, const ObjectPrimitive& believed,
                                 const PickPlaceParameter& parameter, logs::Recorder* rec,
                                 std::uint64_t t0, TaskSkill& skill, double& duration) {
  skill.type = "pick-place";
  PickPlaceResult r;
  // Every control step to the log, as an HFVC skill's: the engine's world on /sim/world and
  // /sim/state, and the hand, pads and arm on /pick_place/step. The first error is kept.
  Status log_status;
  bool first_step = true;
  PickPlaceObserver observer;
  if (rec)
    observer = [&](const PickPlaceStep& k) {
      if (!log_status.is_ok()) return;
      const std::uint64_t t = t0 + static_cast<std::uint64_t>(std::llround(k.time * 1e9));
      pivot::PickPlaceStep m;
      set_timestamp(m.mutable_timestamp(), t);
      m.set_phase(k.phase);
      set_pose(m.mutable_hand_command(), k.X_WG_command);
      set_pose(m.mutable_hand_actual(), k.X_WG_actual);
      m.set_separation(k.separation);
      m.set_grip_force_left(k.grip_left);
      m.set_grip_force_right(k.grip_right);
      set_pose(m.mutable_object_pose(), k.X_WO);
      if (k.q_arm)
        for (int j = 0; j < k.q_arm->size(); ++j) m.add_arm_q((*k.q_arm)[j]);
      log_status = rec->write("/pick_place/step", m, t);
      if (log_status.is_ok())
        log_status = log_physics_state(*rec, *k.model, *k.data, first_step, t0);
      first_step = false;
    };
  PIVOT_RETURN_IF_ERROR(execute_pick_place(scene, believed, parameter, {}, r, observer));
  PIVOT_RETURN_IF_ERROR(log_status);
  skill.outcome = r.end;
  skill.subgoal_reached = r.success;
  skill.before_motion = r.before_motion;
  duration = r.duration;
  if (!r.before_motion) {
    scene.objects[0].X_WO = r.X_WO_end;
    PIVOT_RETURN_IF_ERROR(settle_object(scene, 1.0));
    lift_out_of_boards(scene);
  }
  if (rec) {
    pivot::PickPlaceExecution m;
    set_timestamp(m.mutable_timestamp(),
                  t0 + static_cast<std::uint64_t>(std::llround(r.duration * 1e9)));
    set_pose(m.mutable_grasp_in_object(), parameter.X_OG);
    m.set_width(parameter.width);
    set_pose(m.mutable_placement(), parameter.X_WO_place);
    m.set_success(r.success);
    m.set_end(r.end);
    m.set_reason(r.reason);
    m.set_position_error(r.position_error);
    m.set_rotation_error(r.rotation_error);
    set_pose(m.mutable_final_pose(), r.X_WO_end);
    m.set_duration(r.duration);
    PIVOT_RETURN_IF_ERROR(rec->write(
        "/task/pick_place", m, t0 + static_cast<std::uint64_t>(std::llround(r.duration * 1e9))));
  }
  return Status::ok();
}

Status execute_action(Scene& scene, const ObjectPrimitive& believed,
                      const std::vector<EnvironmentPlane>& planes, const PlannerAction& action,
                      const TaskRunOptions& o, const TaskActions& generator, logs::Recorder* rec,
                      std::uint64_t t0, TaskSkill& skill, double& duration) {
  if (action.kind == ActionKind::kPickPlace)
    return execute_pick_place_action(scene, believed, generator.pick_places().at(action.pick_place),
                                     rec, t0, skill, duration);
  skill.type = action_name(action);
  std::unique_ptr<SimSkillRobot> robot;
  SimSkillRobotOptions ro;
  ro.seed = scene.seed;
  PIVOT_RETURN_IF_ERROR(SimSkillRobot::create(scene, ro, robot));
  const int body = robot->object_body();
  const Eigen::Isometry3d X_BO = robot->data().X_WB[body].inverse() * scene.objects[0].X_WO;
  robot->set_observed_frame(believed.X_WO);
  ExecutionTask task;
  task.object = believed;
  task.planes = planes;
  task.parameter = action.hfvc;
  task.mass = scene.objects[0].mass;
  ExecutionOptions execution = o.execution;
  execution.time_limit = o.skill_time_limit;
  HfvcSynthesizer synthesizer(execution.hfvc);
  ExecutionResult r;
  PIVOT_RETURN_IF_ERROR(
      execute_and_log(task, action.hfvc.subgoal.slot, *robot, execution, synthesizer, rec, t0, r));
  skill.outcome = std::string(execution_end_name(r.end)) + ", " + execution_outcome_name(r.outcome);
  skill.subgoal_reached = r.within_tolerance;
  // Left where it was, whatever the label: a topple that did not tip the object over and did not
  // move it either is as much a skill not to repeat from here as a push that did not move it.
  const PoseComparison moved = compare_object_poses(believed, r.X_WO_start, r.X_WO_reached);
  skill.no_motion = !r.within_tolerance && moved.position_error < 0.005 &&
                    moved.rotation_error < 3 * M_PI / 180 && moved.same_stable_pose;
  skill.did_not_topple = r.outcome == ExecutionOutcome::kDidNotTopple;
  duration = r.duration;
  scene.objects[0].X_WO = robot->data().X_WB[body] * X_BO;
  PIVOT_RETURN_IF_ERROR(settle_object(scene, 1.0));
  lift_out_of_boards(scene);
  return Status::ok();
}

}  // namespace

Status run_task(const Task& task, const TaskRunOptions& o, PreconditionScorer& scorer,
                logs::Recorder* rec, TaskResult& out) {
  out = TaskResult{};
  PIVOT_RETURN_IF_ERROR(check_planner_options(o.planner));
  if (o.max_skills < 1) return Status::error("task: max_skills must be at least 1");
  if (!(o.skill_time_limit > 0 && o.skill_time_limit <= 60))
    return Status::error("task: the skill time limit must be in (0, 60] s");
  PIVOT_RETURN_IF_ERROR(check_goal(task));
  if (o.mode == PlannerMode::kDyn && !scorer.has_dynamics())
    return Status::error("task: mode dyn needs a model with the dynamics head (" + scorer.name() +
                         " has none)");
  if (!(o.est_primitive_time_limit > 0 && o.est_primitive_time_limit <= 60))
    return Status::error("task: the est-primitive time limit must be in (0, 60] s");
  FeasibleScorer feasible;
  EstimatedScorerOptions eo;
  eo.execution = o.execution;
  eo.mass = task.scene.objects.empty() ? 0.3 : task.scene.objects[0].mass;
  eo.time_limit = o.est_primitive_time_limit;
  EstimatedPrimitiveScorer estimated(eo);
  PreconditionScorer& base =
      o.mode == PlannerMode::kNoPc           ? static_cast<PreconditionScorer&>(feasible)
      : o.mode == PlannerMode::kEstPrimitive ? static_cast<PreconditionScorer&>(estimated)
                                             : scorer;
  RememberingScorer score(base);
  Scene scene = task.scene;
  std::uint64_t t = 1'000'000;  // ns of log time: each round and skill after the previous
  Eigen::Isometry3d X_Wg_round = task.X_WO_goal;  // the goal the generator aims at this round
  TaskActions generator(scene, o, o.goal_subgoals ? &X_Wg_round : nullptr);
  // The last perceived frame carried with the object through the skills that followed it: the
  // robot's tracking of the object while it acts (the skill's observed frame, and the hand's during
  // a pick-and-place), which keeps the goal's axis labelling from one perception to the next.
  struct {
    bool valid = false;
    Eigen::Matrix3d R_W = Eigen::Matrix3d::Identity();
    Eigen::Vector3d dimensions = Eigen::Vector3d::Zero();
    Eigen::Isometry3d X_Wg = Eigen::Isometry3d::Identity();
  } tracking;
  // The perceived poses (with that perception's dimensions) that executed skills started from:
  // the planner's revisit penalty (PlannerOptions::revisit_penalty).
  struct Visit {
    Eigen::Isometry3d X_WO;
    Eigen::Vector3d dimensions;
  };
  std::vector<Visit> visited;
  for (int round = 0;; ++round) {
    Perceived seen;
    std::string failure;
    perceive_round(scene, o.truth, mix_seed(scene.seed, 3, static_cast<std::uint64_t>(round)), seen,
                   failure);
    if (!failure.empty()) {
      // Named for people from the truth: an object pushed out of the shelf is not seen in it.
      const ObjectPrimitive truth = true_primitive(scene.objects[0]);
      const bool outside =
          environment_penetration(truth, truth.X_WO, shelf_planes(scene.shelf)) > 0.01;
      out.end = outside ? "object left the shelf" : "perception failed";
      out.reason = failure;
      break;
    }
    PlanningProblem problem;
    problem.object = seen.object;
    problem.planes = seen.planes;
    problem.object_xyz = seen.object_xyz;
    problem.env_xyz = seen.env_xyz;
    // The goal in the perceived frame's axis labelling: carried from the last round's by tracking
    // where it can be, else paired by the dimensions (the task's object gives its own).
    Eigen::Isometry3d X_Wg;
    if (!(tracking.valid && goal_in_tracked_frame(seen.object, tracking.dimensions, tracking.R_W,
                                                  tracking.X_Wg, X_Wg)))
      X_Wg = goal_in_primitive_frame(seen.object, true_primitive(scene.objects[0]).dimensions,
                                     task.X_WO_goal);
    problem.X_WO_goal = X_Wg;
    for (const Visit& v : visited)
      problem.visited.push_back(goal_in_primitive_frame(seen.object, v.dimensions, v.X_WO));
    generator.set_goal(X_Wg);
    PlannerOptions po = o.planner;
    po.seed = mix_seed(o.planner.seed, 4, static_cast<std::uint64_t>(round));
    if (o.mode == PlannerMode::kDyn) po.use_dynamics = true;
    generator.clear();
    PlanResult plan;
    const auto t_plan = std::chrono::steady_clock::now();
    PIVOT_RETURN_IF_ERROR(pivot::plan(problem, generator, score, po, plan));
    out.planning_seconds.push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_plan).count());
    ++out.rounds;
    out.plan_lengths.push_back(static_cast<int>(plan.path.size()));
    if (rec) {
      // What the robot saw: the first round's capture as a scene (cameras' depth images and
      // calibrations, the fused cloud, the truth, the scene file attached), and every round's
      // perception (segmentation, primitive, planes, contacts) at the round's log time.
      if (round == 0) PIVOT_RETURN_IF_ERROR(log_scene(*rec, scene, seen.capture, {}, t));
      if (seen.perceived)
        PIVOT_RETURN_IF_ERROR(
            log_perception(*rec, seen.perception, seen.capture.fused.positions, t));
      PIVOT_RETURN_IF_ERROR(log_round(*rec, round, o, score.name(), seen, X_Wg, plan, t));
    }
    if (!o.png_dir.empty())
      PIVOT_RETURN_IF_ERROR(
          write_round_image(scene, seen, X_Wg, plan, o.png_dir, round, out.images));
    t += 1'000'000;
    if (o.report) o.report(round_line(round, plan, generator.pick_places().size()));
    if (plan.outcome == PlanOutcome::kAtGoal) {
      out.end = "goal reached";
      out.reason = "the perceived object is within the goal tolerance";
      break;
    }
    if (plan.outcome == PlanOutcome::kNoAction) {
      out.end = "no plan";
      out.reason = plan.reason;
      break;
    }
    if (out.skills_executed >= o.max_skills) {
      out.end = "step limit";
      out.reason = std::to_string(o.max_skills) + " skills executed without reaching the goal";
      break;
    }
    // Each blocked pick-and-place is remembered and not offered again, so this ends; the bound
    // is for a generator that keeps offering blocked paths.
    if (static_cast<int>(out.skills.size()) - out.skills_executed >= 4 * o.max_skills) {
      out.end = "step limit";
      out.reason =
          std::to_string(4 * o.max_skills) + " pick-and-place paths found blocked before moving";
      break;
    }
    // The first action, or (no-replan) the whole plan open loop, each on the state the plan
    // expected it to start from.
    const std::size_t n_exec = o.mode == PlannerMode::kNoReplan ? plan.path.size() : 1;
    for (std::size_t k = 0; k < n_exec && out.skills_executed < o.max_skills; ++k) {
      const PlanNode& node = plan.nodes[plan.path[k]];
      ObjectPrimitive believed = seen.object;
      believed.X_WO = plan.nodes[node.parent].X_WO;
      TaskSkill skill;
      double duration = 0;
      const Eigen::Isometry3d X_WO_true_before = scene.objects[0].X_WO;
      PIVOT_RETURN_IF_ERROR(execute_action(scene, believed, seen.planes, node.action, o, generator,
                                           rec, t, skill, duration));
      tracking.valid = true;
      tracking.R_W = (scene.objects[0].X_WO * X_WO_true_before.inverse() * believed.X_WO).linear();
      tracking.dimensions = seen.object.dimensions;
      tracking.X_Wg = X_Wg;
      t += static_cast<std::uint64_t>(std::llround(duration * 1e9)) + 1'000'000;
      if (node.action.kind == ActionKind::kHfvc) {
        skill.contact_W = believed.X_WO * node.action.hfvc.contact.p_OC;
        skill.subgoal_W = node.action.hfvc.subgoal.X_WO;
        if (o.avoid_failed && skill.no_motion)
          generator.remember_failure(skill.contact_W, skill.subgoal_W);
        if (o.avoid_failed && !skill.subgoal_reached)
          score.remember(believed.X_WO, skill.contact_W, skill.subgoal_W,
                         skill.no_motion        ? RememberingScorer::Kind::kNoMotion
                         : skill.did_not_topple ? RememberingScorer::Kind::kDidNotTopple
                                                : RememberingScorer::Kind::kMissed);
      } else {
        const PickPlaceParameter& pp = generator.pick_places().at(node.action.pick_place);
        skill.grasp_W = believed.X_WO * pp.X_OG;
        skill.placement_W = pp.X_WO_place;
        if (o.avoid_failed && !skill.subgoal_reached)
          generator.remember_pick_place_failure(skill.grasp_W, skill.placement_W,
                                                skill.before_motion);
      }
      if (!skill.before_motion) {
        ++out.skills_executed;
        visited.push_back({believed.X_WO, seen.object.dimensions});
      }
      out.skills.push_back(skill);
      if (o.report) {
        // In simulation the truth is known: how far the object now is from the goal.
        const ObjectPrimitive now = true_primitive(scene.objects[0]);
        const PoseComparison c = compare_object_poses(now, now.X_WO, task.X_WO_goal);
        char tail[96];
        std::snprintf(tail, sizeof tail, "; now %.1f mm, %.1f deg from the goal",
                      c.position_error * 1e3, c.rotation_error * 180 / M_PI);
        o.report("  skill " + std::to_string(out.skills.size()) + ": " + skill.type + ": " +
                 skill.outcome + (skill.subgoal_reached ? " (subgoal reached)" : "") +
                 (skill.before_motion ? " (found before moving, not counted)" : "") + tail);
      }
    }
    if (o.mode == PlannerMode::kNoReplan) {
      out.end = "plan executed";
      out.reason = "the first plan, executed open loop";
      break;
    }
    if (round > 0) ++out.replans;
  }
  if (out.rounds > 1) out.replans = out.rounds - 1;
  // Judged on the truth.
  const ObjectPrimitive truth = true_primitive(scene.objects[0]);
  const PoseComparison c = compare_object_poses(truth, scene.objects[0].X_WO, task.X_WO_goal);
  out.position_error = c.position_error;
  out.rotation_error = c.rotation_error;
  out.X_WO_final = scene.objects[0].X_WO;
  out.success = at_goal(truth, scene.objects[0].X_WO, task.X_WO_goal, o.planner);
  if (rec) {
    pivot::TaskResult m;
    set_timestamp(m.mutable_timestamp(), t);
    m.set_success(out.success);
    m.set_end(out.end);
    m.set_reason(out.reason);
    m.set_skills_executed(out.skills_executed);
    m.set_rounds(out.rounds);
    m.set_position_error(out.position_error);
    m.set_rotation_error(out.rotation_error);
    set_pose(m.mutable_final_pose(), out.X_WO_final);
    set_pose(m.mutable_goal_pose(), task.X_WO_goal);
    for (const TaskSkill& s : out.skills)
      m.add_skills(s.type + ": " + s.outcome + (s.before_motion ? " (found before moving)" : ""));
    PIVOT_RETURN_IF_ERROR(rec->write("/task/result", m, t));
  }
  return Status::ok();
}

}  // namespace pivot::sim
