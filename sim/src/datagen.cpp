// One scene of data generation and its samples (datagen.hpp); the shards are datagen_shards.cpp.
#include "pivot/sim/datagen.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <random>

#include "observation_internal.hpp"
#include "pivot/parameter_encoding.hpp"
#include "pivot/sim/skill_robot.hpp"

namespace pivot::sim {

using internal::mix_seed;

namespace {

// Seconds since the last lap, added to a stage (benchmarks only).
class Lap {
 public:
  void add(double* stage) {
    const auto now = std::chrono::steady_clock::now();
    if (stage) *stage += std::chrono::duration<double>(now - last_).count();
    last_ = now;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

}  // namespace

Status check_scene_options(const SceneRunOptions& o) {
  if (o.params_per_scene < 0)
    return Status::error("params_per_scene is " + std::to_string(o.params_per_scene) +
                         ", not 0 (all) or more");
  if (!(o.position_noise >= 0) || !(o.rotation_noise >= 0) || !std::isfinite(o.position_noise) ||
      !std::isfinite(o.rotation_noise))
    return Status::error("position and rotation noise must be finite and non-negative");
  if (o.object_points < 0 || o.env_points < 0)
    return Status::error("object_points and env_points must be 0 (all) or more");
  if (!(o.sampler.scale_min > 0) || !(o.sampler.scale_max >= o.sampler.scale_min) ||
      !std::isfinite(o.sampler.scale_max))
    return Status::error("the scale range [" + std::to_string(o.sampler.scale_min) + ", " +
                         std::to_string(o.sampler.scale_max) + "] needs 0 < min <= max");
  return Status::ok();
}

namespace {

// The estimate (or the truth) and the kept points of a sampled scene; sets out.skipped when
// perception fails.
void observe_scene(std::uint64_t seed, const SceneRunOptions& o, SceneRun& out, Lap& lap,
                   StageSeconds* seconds) {
  SceneCapture cap;
  if (const Status s = capture_scene(out.scene, o.capture, cap); !s.is_ok()) {
    out.skipped = "capture: " + s.message();
    return;
  }
  lap.add(seconds ? &seconds->capture : nullptr);
  internal::ModelObservation seen;
  out.skipped = internal::observe_for_model(out.scene, cap, o.truth, o.object_points, o.env_points,
                                            seed, seen);
  if (!out.skipped.empty()) return;
  out.object = std::move(seen.object);
  out.planes = std::move(seen.planes);
  out.object_xyz = std::move(seen.object_xyz);
  out.env_xyz = std::move(seen.env_xyz);
  lap.add(seconds ? &seconds->perception : nullptr);
}

}  // namespace

bool label_of(const ExecutionResult& result) { return result.precondition_satisfied; }

bool strict_label_of(const ExecutionResult& result) {
  return result.position_error <= kStrictPositionTolerance &&
         result.rotation_error <= kStrictRotationTolerance && result.same_stable_pose;
}

bool object_near_wall(const Scene& scene, double gap) {
  if (scene.objects.empty()) return false;
  const ObjectPrimitive truth = true_primitive(scene.objects[0]);
  for (const EnvironmentPlane& plane : shelf_planes(scene.shelf)) {
    if (plane.role == PlaneRole::kFloor) continue;
    for (const Eigen::Vector3d& p_O : primitive_support_points(truth)) {
      const Eigen::Vector3d p = truth.X_WO * p_O, d = p - plane.centre_W;
      const bool over = std::abs(d.dot(plane.axis_u_W)) <= plane.half_size(0) + gap &&
                        std::abs(d.dot(plane.axis_v_W)) <= plane.half_size(1) + gap;
      if (over && std::abs(plane.normal_W.dot(p) - plane.offset) <= gap) return true;
    }
  }
  return false;
}

Status run_scene(std::uint64_t seed, const SceneRunOptions& o, SceneRun& out,
                 const ExecutionCallback& on_execution, StageSeconds* seconds) {
  PIVOT_RETURN_IF_ERROR(check_scene_options(o).with_context("datagen"));
  out = SceneRun{};
  Lap lap;
  if (const Status s = sample_scene(seed, o.sampler, out.scene); !s.is_ok()) {
    out.skipped = "sampling: " + s.message();
    return Status::ok();
  }
  out.near_wall = object_near_wall(out.scene);
  lap.add(seconds ? &seconds->scene : nullptr);
  observe_scene(seed, o, out, lap, seconds);
  if (!out.skipped.empty()) return Status::ok();
  if (const Status s = generate_parameters(out.object, out.planes, {}, out.parameters);
      !s.is_ok() || out.parameters.empty()) {
    out.skipped = s.is_ok() ? "no parameters" : "parameters: " + s.message();
    return Status::ok();
  }
  // Which parameters run: all in order, or the same seeded shuffle as bench_skill.
  out.chosen.resize(out.parameters.size());
  std::iota(out.chosen.begin(), out.chosen.end(), 0);
  if (o.params_per_scene > 0) {
    std::mt19937_64 rng(seed);
    std::shuffle(out.chosen.begin(), out.chosen.end(), rng);
    out.chosen.resize(std::min(out.chosen.size(), static_cast<std::size_t>(o.params_per_scene)));
  }
  lap.add(seconds ? &seconds->parameters : nullptr);

  HfvcSynthesizer synthesizer;
  SimSkillRobotOptions robot_options;
  robot_options.with_arm = o.with_arm;
  robot_options.position_noise = o.position_noise;
  robot_options.rotation_noise = o.rotation_noise;
  for (std::size_t k = 0; k < out.chosen.size(); ++k) {
    const int index = out.chosen[k];
    robot_options.seed = mix_seed(seed, 3, static_cast<std::uint64_t>(index));
    std::unique_ptr<SimSkillRobot> robot;
    PIVOT_RETURN_IF_ERROR(SimSkillRobot::create(out.scene, robot_options, robot)
                              .with_context("datagen: scene " + std::to_string(seed)));
    robot->set_observed_frame(out.object.X_WO);
    const ExecutionTask task{out.object, out.planes, out.parameters[index],
                             out.scene.objects[0].mass};
    ExecutionResult result;
    if (const Status s = execute_hfvc(task, *robot, o.execution, synthesizer, result); !s.is_ok()) {
      out.errors.push_back("parameter " + std::to_string(index) + ": " + s.message());
      continue;
    }
    lap.add(seconds ? &seconds->execution : nullptr);
    if (on_execution) on_execution(out, static_cast<int>(k), result);
    lap.add(seconds ? &seconds->writing : nullptr);
  }
  return Status::ok();
}

DatagenSample make_sample(const SceneRun& run, int k, const ExecutionResult& result) {
  DatagenSample s;
  const int index = run.chosen.at(static_cast<std::size_t>(k));
  const HfvcParameter& parameter = run.parameters.at(static_cast<std::size_t>(index));
  const SceneObject& object = run.scene.objects.at(0);
  s.scene_id = run.scene.seed;
  s.object_xyz = run.object_xyz;
  s.env_xyz = run.env_xyz;
  s.param = encode_parameter(run.object, parameter, centroid_of_points(run.object_xyz));
  s.label = label_of(result) ? 1 : 0;
  s.strict_label = strict_label_of(result) ? 1 : 0;
  // The reached pose from the subgoal: world x, y and the yaw about world z, to the reached pose's
  // symmetric equivalent nearest the subgoal (a box's half turn is no turn to the head).
  const std::array<double, 3> d =
      planar_delta_over_symmetries(run.object, parameter.subgoal.X_WO, result.X_WO_reached);
  s.has_reached_delta = true;
  s.reached_delta = {static_cast<float>(d[0]), static_cast<float>(d[1]),
                     static_cast<float>(d[2])};
  for (int i = 0; i < 3; ++i) s.object_scale[i] = static_cast<float>(object.scale[i]);
  s.object_name = object.name;
  s.parameter_type = parameter_type_name(parameter);
  s.end = execution_end_name(result.end);
  s.near_wall = run.near_wall;
  s.add = result.add;
  s.position_error = result.position_error;
  s.rotation_error = result.rotation_error;
  s.parameter_index = index;
  return s;
}

}  // namespace pivot::sim
