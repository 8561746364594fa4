// Sampled tasks and task files (task.hpp).
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "pivot/sim/capture.hpp"
#include "pivot/sim/datagen.hpp"
#include "pivot/sim/skill_robot.hpp"
#include "pivot/sim/task.hpp"
#include "task_internal.hpp"

namespace pivot::sim {

namespace {

using Eigen::Vector3d;

Status fail(const std::string& m) { return Status::error(m); }

// The task's object moved to X_WO.
Scene scene_at(const Scene& scene, const Eigen::Isometry3d& X_WO) {
  Scene s = scene;
  s.objects[0].X_WO = X_WO;
  return s;
}

// One draw of a goal pose (rotation, then a place on the floor in the middle or at a wall).
bool draw_goal(const Task& task, const TaskSamplerOptions& o, bool at_wall, bool other_pose,
               std::mt19937_64& rng, Eigen::Isometry3d& X_Wg) {
  const ObjectPrimitive start = true_primitive(task.scene.objects[0]);
  const std::vector<EnvironmentPlane> planes = shelf_planes(task.scene.shelf);
  EnvironmentAxes axes;
  if (!environment_axes(planes, axes).is_ok()) return false;
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Eigen::Matrix3d R = start.X_WO.linear();
  if (other_pose) {
    // Tipped over a bottom edge: a quarter turn about one of the object's own horizontal axes
    // (a yawed box turned about a shelf axis would stand tilted on an edge, a pose it cannot
    // rest in), or for a lying cylinder the horizontal axis across its own.
    const bool first = rng() & 1;
    const double sign = (rng() & 1) ? 1.0 : -1.0;
    Vector3d axis = first ? axes.x_W : axes.y_W;
    const auto level = [&](const Vector3d& v) {
      return Vector3d((v - v.dot(axes.z_W) * axes.z_W).normalized());
    };
    if (start.type == PrimitiveType::kCuboid) {
      int up = 0;
      for (int i = 1; i < 3; ++i)
        if (std::abs(R.col(i).dot(axes.z_W)) > std::abs(R.col(up).dot(axes.z_W))) up = i;
      axis = level(R.col((up + (first ? 1 : 2)) % 3));
    } else if (std::abs(R.col(2).dot(axes.z_W)) < std::sqrt(0.5)) {
      axis = level(axes.z_W.cross(R.col(2)));
    }
    R = Eigen::AngleAxisd(sign * 0.5 * M_PI, axis).toRotationMatrix() * R;
    ObjectPrimitive turned = start;
    turned.X_WO.linear() = R;
    if (stable_pose(start, start.X_WO, axes.z_W) == stable_pose(turned, turned.X_WO, axes.z_W))
      return false;  // a lying cylinder turned about its own axis
  }
  R = Eigen::AngleAxisd(o.max_yaw * unit(rng), axes.z_W).toRotationMatrix() * R;
  if (start.type == PrimitiveType::kCylinder) {
    // Turned about its own axis (a symmetry) so that its bounding box, which scenes check, stands
    // level: O x horizontal.
    const Vector3d u = R.transpose() * axes.z_W;
    if (std::hypot(u.x(), u.y()) > 1e-9)
      R = R * Eigen::AngleAxisd(std::atan2(-u.x(), u.y()), Vector3d::UnitZ()).toRotationMatrix();
  }
  ObjectPrimitive goal = start;
  goal.X_WO.linear() = R;
  const EnvironmentPlane& floor = planes.front();
  // A point of the floor's patch, then the centre at the resting height above it.
  const double eu = primitive_half_extent(goal, floor.axis_u_W),
               ev = primitive_half_extent(goal, floor.axis_v_W);
  const double ru = floor.half_size(0) - eu, rv = floor.half_size(1) - ev;
  if (ru <= 0 || rv <= 0) return false;
  Vector3d c = floor.centre_W + ru * unit(rng) * floor.axis_u_W + rv * unit(rng) * floor.axis_v_W;
  if (at_wall) {
    std::vector<const EnvironmentPlane*> walls;
    for (const EnvironmentPlane& p : planes)
      if (p.role != PlaneRole::kFloor) walls.push_back(&p);
    if (walls.empty()) return false;
    const EnvironmentPlane& w =
        *walls[std::uniform_int_distribution<std::size_t>(0, walls.size() - 1)(rng)];
    const double depth =
        w.offset + primitive_half_extent(goal, w.normal_W) + o.wall_gap - w.normal_W.dot(c);
    c += depth * w.normal_W;
  }
  c += (floor.offset + primitive_half_extent(goal, floor.normal_W) - floor.normal_W.dot(c)) *
       floor.normal_W;
  goal.X_WO.translation() = c;
  if (!at_wall)
    for (const EnvironmentPlane& p : planes)
      if (p.role != PlaneRole::kFloor) {
        // Distance of the object from the wall's face; far behind it (the other side of a
        // divider) the face is not this object's wall.
        const double gap = p.normal_W.dot(c) - p.offset - primitive_half_extent(goal, p.normal_W);
        if (gap < o.middle_clearance && gap > -primitive_half_extent(goal, p.normal_W) &&
            plane_patch_contains(p, c, goal))
          return false;
      }
  X_Wg = goal.X_WO;
  return true;
}

}  // namespace

bool plane_patch_contains(const EnvironmentPlane& p, const Vector3d& c, const ObjectPrimitive& o) {
  const Vector3d r = c - p.centre_W;
  return std::abs(r.dot(p.axis_u_W)) <= p.half_size(0) + primitive_half_extent(o, p.axis_u_W) &&
         std::abs(r.dot(p.axis_v_W)) <= p.half_size(1) + primitive_half_extent(o, p.axis_v_W);
}

Status check_goal(const Task& task) {
  if (task.scene.objects.empty()) return fail("task: the scene has no object");
  const Eigen::Isometry3d& X = task.X_WO_goal;
  if (!X.matrix().allFinite()) return fail("goal: the pose is not finite");
  const Eigen::Matrix3d R = X.linear();
  if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 || R.determinant() < 0)
    return fail("goal: the rotation is not a proper rotation");
  ObjectPrimitive goal = true_primitive(task.scene.objects[0]);
  goal.X_WO = X;
  const std::vector<EnvironmentPlane> planes = shelf_planes(task.scene.shelf);
  const double depth = environment_penetration(goal, X, planes);
  if (depth > 0.001) {
    char m[160];
    std::snprintf(m, sizeof m,
                  "goal: the object at the goal penetrates the shelf or leaves it (by %.1f mm)",
                  depth * 1e3);
    return fail(m);
  }
  if (Status s = validate_scene(scene_at(task.scene, X)); !s.is_ok())
    return s.with_context("goal: the object at the goal");
  return Status::ok();
}

Status sample_task(std::uint64_t seed, const TaskSamplerOptions& o, Task& out) {
  if (!(o.wall_gap >= 0 && o.middle_clearance >= 0 && o.max_yaw >= 0 && o.min_distance >= 0))
    return fail("task sampler: gaps, clearance, yaw and distance must not be negative");
  out = Task{};
  const bool start_wall = seed & 1, goal_wall = (seed >> 1) & 1, other_pose = (seed >> 2) & 1;
  SamplerOptions so = o.scene;
  so.placements = start_wall ? std::vector<Placement>{Placement::kNearWall, Placement::kCorner}
                             : std::vector<Placement>{Placement::kMiddle};
  // A scene whose object has no goal of the segment (a box too tall for the shelf once toppled)
  // is drawn again, from seed + k·2^40 (k = 1..7), the segment kept.
  for (std::uint64_t attempt = 0; attempt < 8; ++attempt) {
    const std::uint64_t scene_seed = seed + (attempt << 40);
    if (Status s = sample_scene(scene_seed, so, out.scene); !s.is_ok())
      return s.with_context("task " + std::to_string(seed));
    out.start_near_wall = object_near_wall(out.scene);
    out.goal_near_wall = goal_wall;
    out.same_stable_pose = !other_pose;
    std::mt19937_64 rng(scene_seed * 0x9E3779B97F4A7C15ull + 77);
    const ObjectPrimitive start = true_primitive(out.scene.objects[0]);
    // A divider spans the shelf's whole depth and height: no skill carries the object past it, so
    // the goal stays on the start's side (S x of the same sign).
    const Eigen::Isometry3d X_SW = out.scene.shelf.X_WS().inverse();
    const bool divided = out.scene.shelf.variant == ShelfVariant::kMiddleWall;
    for (int draw = 0; draw < 200; ++draw) {
      Eigen::Isometry3d X_Wg;
      if (!draw_goal(out, o, goal_wall, other_pose, rng, X_Wg)) continue;
      if (pose_distance(start, start.X_WO, X_Wg, 0.5) < o.min_distance) continue;
      if (divided && (X_SW * start.X_WO.translation()).x() * (X_SW * X_Wg.translation()).x() <= 0)
        continue;
      out.X_WO_goal = X_Wg;
      if (check_goal(out).is_ok()) return Status::ok();
    }
  }
  return fail("task " + std::to_string(seed) + ": no valid goal pose in 200 draws on 8 scenes");
}

std::string task_to_json(const Task& task) {
  nlohmann::ordered_json j;
  j["scene"] = nlohmann::ordered_json::parse(scene_to_json(task.scene));
  const Eigen::Quaterniond q(task.X_WO_goal.linear());
  const Vector3d& p = task.X_WO_goal.translation();
  j["goal"] = {{"position", {p.x(), p.y(), p.z()}},
               {"quaternion_xyzw", {q.x(), q.y(), q.z(), q.w()}}};
  return j.dump(2) + "\n";
}

Status task_from_json(const std::string& text, Task& out) {
  out = Task{};
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object()) return fail("task: not a JSON object");
  if (!j.contains("scene")) return fail("task: missing field scene");
  if (!j.contains("goal") || !j["goal"].is_object()) return fail("task: missing object goal");
  if (Status s = scene_from_json(j["scene"].dump(), out.scene); !s.is_ok())
    return s.with_context("task: scene");
  const auto numbers = [&](const char* name, std::size_t n, std::vector<double>& v) -> Status {
    const nlohmann::json& g = j["goal"];
    if (!g.contains(name) || !g[name].is_array() || g[name].size() != n)
      return fail("goal." + std::string(name) + " must be " + std::to_string(n) + " numbers");
    v.clear();
    for (const auto& x : g[name]) {
      if (!x.is_number() || !std::isfinite(x.get<double>()))
        return fail("goal." + std::string(name) + " must be " + std::to_string(n) +
                    " finite numbers");
      v.push_back(x.get<double>());
    }
    return Status::ok();
  };
  std::vector<double> p, q;
  PIVOT_RETURN_IF_ERROR(numbers("position", 3, p));
  PIVOT_RETURN_IF_ERROR(numbers("quaternion_xyzw", 4, q));
  const Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
  if (std::abs(quat.norm() - 1) > 1e-6) return fail("goal.quaternion_xyzw must have unit norm");
  out.X_WO_goal = Eigen::Isometry3d::Identity();
  out.X_WO_goal.linear() = quat.normalized().toRotationMatrix();
  out.X_WO_goal.translation() = Vector3d(p[0], p[1], p[2]);
  PIVOT_RETURN_IF_ERROR(check_goal(out));
  // The segment, measured.
  out.start_near_wall = object_near_wall(out.scene);
  out.goal_near_wall = object_near_wall(scene_at(out.scene, out.X_WO_goal));
  const ObjectPrimitive o = true_primitive(out.scene.objects[0]);
  out.same_stable_pose = stable_pose(o, o.X_WO) == stable_pose(o, out.X_WO_goal);
  return Status::ok();
}

Status load_task(const std::string& path, Task& out) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail("cannot open task file " + path);
  std::stringstream ss;
  ss << in.rdbuf();
  return task_from_json(ss.str(), out).with_context(path);
}

Status save_task(const Task& task, const std::string& path) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) return fail("cannot write task file " + path);
  f << task_to_json(task);
  f.close();
  if (!f) return fail("writing task file " + path + " failed");
  return Status::ok();
}

const char* planner_mode_name(PlannerMode mode) {
  switch (mode) {
    case PlannerMode::kFull:
      return "full";
    case PlannerMode::kNoPc:
      return "no-pc";
    case PlannerMode::kNoParams:
      return "no-params";
    case PlannerMode::kOnlyPickPlace:
      return "only-pick-place";
    case PlannerMode::kNoReplan:
      return "no-replan";
    case PlannerMode::kDyn:
      return "dyn";
    case PlannerMode::kEstPrimitive:
      return "est-primitive";
  }
  return "?";
}

Status parse_planner_mode(const std::string& name, PlannerMode& out) {
  for (PlannerMode m :
       {PlannerMode::kFull, PlannerMode::kNoPc, PlannerMode::kNoParams, PlannerMode::kOnlyPickPlace,
        PlannerMode::kNoReplan, PlannerMode::kDyn, PlannerMode::kEstPrimitive})
    if (name == planner_mode_name(m)) {
      out = m;
      return Status::ok();
    }
  return fail("unknown planner mode '" + name +
              "' (full, no-pc, no-params, only-pick-place, no-replan, dyn, est-primitive)");
}

}  // namespace pivot::sim
