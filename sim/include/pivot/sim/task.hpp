// Tasks and the closed task loop (docs/planner.md): a scene and a goal pose for its first object;
// sampled from a seed in the segments of the paper's Figure 13 (start and goal in the middle or
// at a wall, same or another stable pose), or read from a task file. The loop perceives the
// scene, plans with the greedy real-time A* (pivot/planner.hpp), executes the plan's first skill
// in the contact engine, perceives again and replans, until the goal, a step limit or no plan.
//
// Frames and units: world W, metres, radians, seconds; log time in nanoseconds from the task's
// start (simulated time, never the wall clock).
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pivot/hfvc_execution.hpp"
#include "pivot/logs/status.hpp"
#include "pivot/planner.hpp"
#include "pivot/sim/scene.hpp"

namespace pivot::logs {
class Recorder;
}

namespace pivot::sim {

using logs::Status;

// Copyable and movable.
struct Task {
  Scene scene;  // scene.objects[0] is the object to move, at its start pose
  Eigen::Isometry3d X_WO_goal = Eigen::Isometry3d::Identity();  // the goal pose of its frame O
  // The task's segment (Figure 13), as sampled or as measured for a task file.
  bool start_near_wall = false, goal_near_wall = false, same_stable_pose = true;
};

struct TaskSamplerOptions {
  SamplerOptions scene;                 // placements are set per seed to balance the segments
  double wall_gap = 0.005;              // m: a goal at a wall is this far from it
  double middle_clearance = 0.02;       // m: a goal in the middle is at least this far from walls
  double max_yaw = 0.7853981633974483;  // rad: the goal's planar rotation is uniform in ±this
  double min_distance = 0.03;           // m + 0.5/rad: goals nearer the start are drawn again
};

// A task drawn reproducibly from `seed`: the segment from the seed's low bits (start at a wall when
// bit 0, goal at a wall when bit 1, another stable pose when bit 2), the scene from sample_scene,
// the goal drawn until it is inside the shelf, clear of it (environment_penetration ≤ 0, and the
// scene valid with the object moved there) and not within min_distance of the start; after 200
// draws without one the scene is drawn again from seed + k·2^40 (k = 1..7; scene.seed says which).
// Errors: those of sample_scene, bad options, no valid goal on 8 scenes (named with the seed).
[[nodiscard]] Status sample_task(std::uint64_t seed, const TaskSamplerOptions& options, Task& out);

// Task files: {"scene": {...a scene file...}, "goal": {"position": [x, y, z],
// "quaternion_xyzw": [x, y, z, w]}}. Parsing validates the scene (scene_from_json) and the goal:
// finite, a unit quaternion, the object at the goal inside the shelf and clear of it. Errors name
// the field ("goal.position must be 3 numbers", "goal: the object at the goal penetrates the
// shelf by 12.0 mm").
[[nodiscard]] std::string task_to_json(const Task& task);
[[nodiscard]] Status task_from_json(const std::string& text, Task& out);
[[nodiscard]] Status load_task(const std::string& path, Task& out);
[[nodiscard]] Status save_task(const Task& task, const std::string& path);
// The checks task_from_json makes of the goal (also for sampled tasks).
[[nodiscard]] Status check_goal(const Task& task);

enum class PlannerMode {
  kFull,           // learned preconditions, HFVC and pick-and-place, replanning
  kNoPc,           // every parameter feasible (p = 1)
  kNoParams,       // a model trained without the parameter inputs (the scorer given)
  kOnlyPickPlace,  // no HFVC skills
  kNoReplan,       // the first plan executed open loop
  kDyn,            // as full, successors corrected by the model's dynamics head (the scorer's)
  // The paper's Est-Primitive: each HFVC action scored by executing it in the contact engine on
  // the estimated primitive and planes (EstimatedPrimitiveScorer; the scorer given is not used)
  kEstPrimitive,
};
[[nodiscard]] const char* planner_mode_name(PlannerMode mode);
[[nodiscard]] Status parse_planner_mode(const std::string& name, PlannerMode& out);

struct TaskRunOptions {
  PlannerMode mode = PlannerMode::kFull;
  PlannerOptions planner;
  int max_skills = 10;          // skills executed at most
  bool truth = false;           // plan on the true primitive and shelf instead of perceiving
  double skill_time_limit = 6;  // s per HFVC skill
  bool pick_place = true;       // offer pick-and-place actions
  // Their fixed probability (the model scores HFVC only): the share of sampled pick-and-place
  // executions that placed within tolerance (docs/pick_place.md, 282 of 300).
  double pick_place_probability = 0.94;
  double pick_place_grid = 0.06;  // m, the placement grid's spacing
  bool goal_subgoals = true;      // add the goal-directed HFVC subgoal (skill_parameters.hpp)
  bool goal_topples = false;      // and the goal-directed topples (goal_topple_subgoals)
  // HfvcActionGenerator::set_overhang_limit: a B.1 subgoal leaving more than this share of the
  // object beyond the floor's edge is not offered (1 turns the check off).
  double overhang_limit = 0.25;
  // HfvcActionGenerator::set_topple_edge_margin: a B.1 topple landing closer than this (m) to an
  // open edge of the floor is not offered (negative: off).
  double topple_edge_margin = 0.0;
  // An HFVC parameter that left the object where it was (no motion) is not offered again at the
  // root while the same contact point and subgoal come up (within 1 cm, and 1 cm and 10° over
  // the primitive's symmetries): the same perception would give it the same score, and the
  // planner would choose it again (docs/planner.md). Likewise a pick-and-place: one whose arm path
  // was found blocked is not offered again with the same grasp and placement (the next grasp is
  // taken), and any failed one halves the probability of placements within 1 cm and 10° of its
  // placement, once per failure. And an HFVC skill that missed its subgoal halves the probability
  // of like actions (start within 3 cm and 15°, contact within 2 cm, motion within 2 cm and 15°);
  // one that did not move the object, of every action into its subgoal from there; a topple that
  // did not tip it, of every topple turning it the same way from within 5 cm (task_memory.hpp).
  bool avoid_failed = true;
  std::string png_dir;            // a debug image of each round, when set
  ExecutionOptions execution;
  // kEstPrimitive: seconds of HFVC execution per simulated action (the executed skill keeps
  // skill_time_limit).
  double est_primitive_time_limit = 3.0;
  // Called with one line per planning round and per executed skill (for a terminal), when set.
  std::function<void(const std::string&)> report;
};

struct TaskSkill {
  std::string type;              // "front-push", ..., "pick-place"
  std::string outcome;           // the execution's end
  bool subgoal_reached = false;  // the skill's own strict label
  bool no_motion = false;        // an HFVC skill that left the object where it was
  bool did_not_topple = false;   // an HFVC topple that left the object in its stable pose
  // A pick-and-place whose arm path the dry runs found blocked before anything moved: nothing was
  // executed, and it does not count against max_skills (TaskResult::skills_executed).
  bool before_motion = false;
  // An HFVC skill's contact point and subgoal, in W, as planned.
  Eigen::Vector3d contact_W = Eigen::Vector3d::Zero();
  Eigen::Isometry3d subgoal_W = Eigen::Isometry3d::Identity();
  // A pick-and-place's grasp pose at the pick and its placement, in W, as planned.
  Eigen::Isometry3d grasp_W = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d placement_W = Eigen::Isometry3d::Identity();
};

struct TaskResult {
  bool success = false;  // the true object within the goal tolerance at the end
  std::string end;       // "goal reached", "no plan", "step limit", "perception failed", ...
  std::string reason;
  int rounds = 0;
  std::vector<TaskSkill> skills;  // every skill tried, in order
  int skills_executed = 0;        // of them, those that moved the robot (max_skills counts these)
  std::vector<int> plan_lengths;                  // of each round's plan
  std::vector<double> planning_seconds;           // wall clock per round (for benchmarks only)
  int replans = 0;                                // rounds after the first
  double position_error = 0, rotation_error = 0;  // the true final pose against the goal
  Eigen::Isometry3d X_WO_final = Eigen::Isometry3d::Identity();
  std::vector<std::string> images;  // written debug images
};

// Runs the loop on `task` (its scene is copied; the object's true pose is carried from skill to
// skill). The scorer is the model for kFull and kNoParams (FeasibleScorer is used for kNoPc
// whatever is given). Logs (when recorder is not null) each round's perception ("/task/perception"
// as a scene update), its plan ("/task/plan", pivot.PlanningRound, and "/task/tree", a scene update
// of the tree), each skill as `pivot skill` logs it, and the end ("/task/result"). Errors: bad
// options, the scorer's errors, a robot that cannot be built, writing; every way the task can fail
// is a TaskResult with its end and reason.
[[nodiscard]] Status run_task(const Task& task, const TaskRunOptions& options,
                              PreconditionScorer& scorer, logs::Recorder* recorder,
                              TaskResult& out);

}  // namespace pivot::sim
