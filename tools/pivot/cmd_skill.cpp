// `pivot skill`: generate a scene's HFVC skill parameters (appendix B.1) and execute one in the
// contact engine (B.2 synthesis, B.3 execution), logging the execution to MCAP. The object and the
// shelf come from perception of the simulated cameras (or, with --truth, from the scene itself).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>

#include "commands.hpp"
#include "pivot/hfvc_execution.hpp"
#include "pivot/logs/recorder.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/physics_log.hpp"
#include "pivot/sim/skill_log.hpp"
#include "pivot/sim/skill_robot.hpp"
#include "skill_run.hpp"

namespace pivot::tools {

namespace {

void check(const logs::Status& s, const std::string& what) {
  if (!s.is_ok()) throw CommandError(what + ": " + s.message());
}

// A parameter's appeal before any precondition model is in the loop: first what a push's
// precondition needs (bench_skill: pushes from directly behind succeed most often): a face square
// to the motion, within 5°, with no planar rotation; or a pivot. The hand drags the object along
// the translation through its sticking patch, so a contact off the line of motion through the
// centre adds a moment about the centre (its lever, (p − c) × t̂ along z): against the subgoal's
// rotation (or with none asked) it turns the object the wrong way. Then a push or slide into the
// shelf (away from the robot) at a contact on the face behind the motion, facing the robot, low
// on the face.
double appeal(const HfvcParameter& p, const EnvironmentAxes& axes, const ObjectPrimitive& object) {
  constexpr double kSquareCos = 0.99619469809174555;  // cos 5°
  const Eigen::Vector3d p_W = object.X_WO * p.contact.p_OC;
  const Eigen::Vector3d c_W = object.X_WO.translation();
  double score = 0;
  if (p.subgoal.kind == SubgoalKind::kTranslate) {
    const Eigen::Vector3d t = p.subgoal.translation_W.normalized();
    const double rotation = p.subgoal.planar_rotation;
    score += 2;
    if (rotation == 0) score += 1;
    score += 2 * t.dot(axes.y_W);
    // The hand pushes along −n: a face behind the motion.
    const Eigen::Vector3d n_W = object.X_WO.linear() * p.contact.n_O;
    const double square = (-n_W).dot(t);
    score += 3 * square;
    if (square >= kSquareCos && rotation == 0) score += 20;
    if (p.motion == MotionType::kPivot) score += 10;
    const double lever = (p_W - c_W).cross(t).dot(axes.z_W);  // m
    score -= (lever * rotation > 0 ? 50 : 200) * std::abs(lever);
  }
  // Topples pushed from the front or a side rarely tip the object over (bench_skill: the box
  // slides instead); from the top they do more often.
  if (p.subgoal.kind == SubgoalKind::kRotate90 && p.side != ContactSide::kTop) score -= 5;
  if (p.side == ContactSide::kFront) score += 2;
  score -= 10 * (p_W - c_W).dot(axes.z_W);  // per metre above the centre
  return score;
}

}  // namespace

int best_looking_parameter(const std::vector<HfvcParameter>& parameters,
                           const ObjectPrimitive& object,
                           const std::vector<EnvironmentPlane>& planes,
                           const std::function<bool(const HfvcParameter&)>& reachable) {
  EnvironmentAxes axes;
  if (parameters.empty() || !environment_axes(planes, axes).is_ok()) return -1;
  // Only parameters whose approach has room for the skills' fingertip.
  const sim::FingertipSpec tip = sim::skill_fingertip();
  const double r = 0.5 * tip.box_size.z(), patch = 0.5 * tip.box_size.head<2>().minCoeff();
  std::vector<std::pair<double, int>> ranked;  // appeal, index
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    if (!approach_obstruction(object, planes, parameters[i], r, patch, {}).empty()) continue;
    ranked.emplace_back(appeal(parameters[i], axes, object), static_cast<int>(i));
  }
  // Most appealing first; among equals (to 1e-12), the first generated.
  std::stable_sort(ranked.begin(), ranked.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first + 1e-12; });
  for (const auto& [a, i] : ranked)
    if (!reachable || reachable(parameters[i])) return i;
  return -1;
}

void prepare_skill(const sim::Scene& scene, const SkillRunOptions& options, SkillOutcome& out) {
  if (scene.objects.empty()) throw CommandError("skill: the scene has no object");
  out = SkillOutcome{};
  // What the robot knows: the perceived object and shelf, or the truth.
  if (options.truth) {
    out.object = sim::true_primitive(scene.objects[0]);
    out.planes = sim::shelf_planes(scene.shelf);
  } else if (options.perceived != nullptr) {
    out.object = options.perceived->object;
    out.planes = options.perceived->planes;
  } else {
    sim::SceneCapture cap;
    check(sim::capture_scene(scene, {}, cap), "capturing the scene");
    PerceptionResult perceived;
    check(perceive(cap.fused.positions, {}, perceived), "perception");
    out.object = perceived.object;
    out.planes = perceived.planes;
  }
  check(generate_parameters(out.object, out.planes, {}, out.parameters), "parameters");
  if (out.parameters.empty())
    throw CommandError("skill: no subgoal survived the environment filter");
  // The arm must reach the approach start (as execute_hfvc places the hand: the fingertip's
  // radius and the standoff off the contact, along its normal), from its home configuration;
  // and some contact forces must balance its first step (start_balance_obstruction).
  HfvcSynthesizer synthesizer;
  const auto reachable = [&](const HfvcParameter& p) {
    if (!start_balance_obstruction(out.object, scene.objects[0].mass, out.planes, p,
                                   sim::skill_fingertip().box_size.head<2>().minCoeff() / 2,
                                   ExecutionOptions{}, synthesizer)
             .empty())
      return false;
    std::unique_ptr<sim::SimSkillRobot> robot;
    if (!sim::SimSkillRobot::create(scene, {}, robot).is_ok()) return false;
    const Eigen::Vector3d n_W = out.object.X_WO.linear() * p.contact.n_O;
    const Eigen::Vector3d p_start = out.object.X_WO * p.contact.p_OC +
                                    n_W * (robot->hand_radius() + ExecutionOptions{}.standoff);
    return robot->place_hand(p_start, -n_W).is_ok();
  };
  out.index = options.parameter >= 0
                  ? options.parameter
                  : best_looking_parameter(out.parameters, out.object, out.planes, reachable);
  if (options.parameter < 0 && out.index < 0) {
    if (options.list_only) return;
    throw CommandError(
        "skill: no parameter can be executed: every one's approach is blocked by the environment "
        "or out of the arm's reach");
  }
  if (out.index < 0 || out.index >= static_cast<int>(out.parameters.size()))
    throw CommandError("skill: --param " + std::to_string(options.parameter) + " is not in 0.." +
                       std::to_string(out.parameters.size() - 1));
}

SkillOutcome run_skill(const sim::Scene& scene, const SkillRunOptions& options,
                       logs::Recorder* recorder, std::uint64_t t0_ns) {
  SkillOutcome out;
  prepare_skill(scene, options, out);

  sim::SimSkillRobotOptions robot_options;
  robot_options.position_noise = options.position_noise;
  robot_options.rotation_noise = options.rotation_noise;
  robot_options.seed = scene.seed;
  std::unique_ptr<sim::SimSkillRobot> robot;
  check(sim::SimSkillRobot::create(scene, robot_options, robot), "skill robot");
  robot->set_observed_frame(out.object.X_WO);
  ExecutionTask task;
  task.object = out.object;
  task.planes = out.planes;
  task.parameter = out.parameters[out.index];
  task.mass = scene.objects[0].mass;  // a catalogue estimate would do
  ExecutionOptions execution;
  execution.time_limit = options.time_limit;
  HfvcSynthesizer synthesizer(execution.hfvc);
  check(sim::execute_and_log(task, out.index, *robot, execution, synthesizer, recorder, t0_ns,
                             out.result),
        "executing the skill");
  if (!options.png_dir.empty() && !scene.cameras.empty()) {
    std::filesystem::create_directories(options.png_dir);
    sim::RgbaImage image;
    check(sim::render_physics_image(robot->model(), robot->data(), scene.cameras.front(), image),
          "skill image");
    out.image = options.png_dir + "/skill_" + scene.cameras.front().name + ".png";
    check(sim::write_png(out.image, image), "skill image");
  }
  return out;
}

void print_skill_outcome(const SkillOutcome& o) {
  const HfvcParameter& p = o.parameters[o.index];
  const ExecutionResult& r = o.result;
  std::printf("skill: parameter %d of %zu (%s, subgoal slot %d, contact face %d)\n", o.index,
              o.parameters.size(), parameter_type_name(p).c_str(), p.subgoal.slot, p.contact.face);
  int modes[3] = {0, 0, 0};
  for (const EnvironmentContact& c : r.contacts) ++modes[static_cast<int>(c.mode)];
  std::printf("skill: contact mode: %d sticking, %d sliding, %d separating\n", modes[0], modes[1],
              modes[2]);
  std::printf(
      "skill: %s (%s); %s: precondition %s, %s the planner's tolerance: position error %.1f mm, "
      "rotation %.1f deg, ADD %.1f mm, %s stable pose; %.2f s (approach %.2f s), %d control "
      "steps, %d with force control, %d failed syntheses\n",
      execution_end_name(r.end), r.reason.c_str(), execution_outcome_name(r.outcome),
      r.precondition_satisfied ? "satisfied" : "not satisfied",
      r.within_tolerance ? "within" : "not within", r.position_error * 1e3,
      r.rotation_error * 180 / M_PI, r.add * 1e3, r.same_stable_pose ? "same" : "different",
      r.duration, r.approach_duration, r.control_steps, r.force_controlled_steps,
      r.synthesis_failures);
  if (!o.image.empty())
    std::printf("debug image: %s (the world at the end of the skill)\n", o.image.c_str());
}

void add_skill_command(CLI::App& app) {
  struct Args {
    std::string scene_file, out = "skill.mcap", png_dir;
    std::uint64_t seed = 1;
    SkillRunOptions run;
    bool list = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* skill = app.add_subcommand(
      "skill", "Execute one HFVC skill parameter in the contact engine and log it");
  skill->add_option("--scene", a->scene_file, "scene file (default: sample one from --seed)");
  skill->add_option("--seed", a->seed, "random seed of the sampled scene")->capture_default_str();
  skill->add_option("--param", a->run.parameter,
                    "parameter index (default: the best-looking one; --list shows them)");
  skill->add_flag("--list", a->list, "list the generated parameters and exit");
  skill->add_flag("--truth", a->run.truth, "use the true object and shelf instead of perception");
  skill->add_option("--position-noise", a->run.position_noise,
                    "std. dev. of the fed-back object position (m)");
  skill->add_option("--rotation-noise", a->run.rotation_noise,
                    "std. dev. of the fed-back object rotation (rad)");
  skill->add_option("--time-limit", a->run.time_limit, "seconds of HFVC execution at most")
      ->capture_default_str();
  skill->add_option("--out,-o", a->out, "MCAP log to write")->capture_default_str();
  skill->add_option("--png-dir", a->png_dir, "also write a debug image of the end state here");
  skill->callback([a] {
    sim::Scene scene;
    scene_from_file_or_seed(a->scene_file, a->seed, scene);
    if (!(a->run.position_noise >= 0) || !(a->run.rotation_noise >= 0))
      throw CommandError("skill: noise must be non-negative");
    if (!(a->run.time_limit > 0 && a->run.time_limit <= 60))
      throw CommandError("skill: --time-limit must be in (0, 60] s");
    if (a->list) {
      SkillOutcome o;
      SkillRunOptions list = a->run;
      list.list_only = true;
      prepare_skill(scene, list, o);
      for (std::size_t i = 0; i < o.parameters.size(); ++i) {
        const HfvcParameter& p = o.parameters[i];
        std::printf("%3zu %-13s subgoal slot %2d contact face %d at (%.3f %.3f %.3f)%s\n", i,
                    parameter_type_name(p).c_str(), p.subgoal.slot, p.contact.face,
                    p.contact.p_OC.x(), p.contact.p_OC.y(), p.contact.p_OC.z(),
                    static_cast<int>(i) == o.index ? "  <- best-looking" : "");
      }
      return;
    }
    logs::Recorder rec;
    open_run_log(rec, a->out, "pivot skill", scene.seed);
    SkillRunOptions run = a->run;
    run.png_dir = a->png_dir;
    const SkillOutcome o = run_skill(scene, run, &rec, 0);
    check(rec.close(), "log");
    print_skill_outcome(o);
    std::printf("wrote %s\n", a->out.c_str());
  });
}

}  // namespace pivot::tools
