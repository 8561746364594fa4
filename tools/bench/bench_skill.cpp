// HFVC skill executions in the contact engine over sampled shelf scenes: executions per minute on
// --threads threads, and the precondition success ratio and mean ADD (over executions whose
// precondition held, as the appendix's Figure 8) per parameter type, beside the ways executions
// ended, on --threads worker processes. Each scene is perceived from its simulated cameras (or
// taken from its truth with
// --truth); --per-scene parameters are drawn from its generated ones with a seeded RNG. The arm
// follows by IK unless --no-arm. See docs/benchmarks.md.
//
// The same figures by object (catalogue name) and by whether the object starts within 1 cm of a
// wall (side, back or divider: the segments of the appendix's Figure 8), and the success ratio
// over the executions that got past the approach check.
//
// Both labels everywhere: "label" is the precondition label (in the subgoal's stable pose, most of
// the way there: docs/skills.md), "strict" the planner's 1.5 cm and 10°. Beside the tables by type,
// object and start, what became of the executions (ExecutionOutcome: the failure classes) per type,
// and the segments physics clearly allows: pushes from directly behind (translation, no planar
// rotation, the contact normal within 25° of the motion), top-slides without rotation, cylinder
// topples.
//
// With --detail, one line per execution before the summary (scene seed, parameter index, type,
// end, outcome, both labels, errors, steps, for translations how squarely the hand is behind
// the motion: 1 pushes, −1 would have to pull, and the share of the weight its first step leaves
// unbalanced, start_balance_obstruction's residual, −1 where not computed), for looking into
// failures with `pivot skill --seed S --param K`.
//
//   bench_skill [--scenes N] [--per-scene K] [--first-seed S] [--threads T] [--truth] [--no-arm]
//               [--detail] [--set NAME=VALUE]...
// --set turns one execution option by name (set_option below), for before/after measurements.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "pivot/hfvc_execution.hpp"
#include "pivot/perception.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/skill_robot.hpp"

namespace {

using Clock = std::chrono::steady_clock;
using namespace pivot;

struct Options {
  int scenes = 100, per_scene = 20, threads = 2;
  std::uint64_t first_seed = 1;
  bool truth = false, arm = true, detail = false;
  ExecutionOptions execution;
};

// --set NAME=VALUE: the execution options that the before/after measurements of docs/skills.md
// turn, by name. False when the name is unknown or the value is not a number.
bool set_option(ExecutionOptions& e, const std::string& assignment) {
  const std::size_t eq = assignment.find('=');
  if (eq == std::string::npos) return false;
  const std::string name = assignment.substr(0, eq);
  char* end = nullptr;
  const double v = std::strtod(assignment.c_str() + eq + 1, &end);
  if (end == assignment.c_str() + eq + 1 || *end != '\0' || !std::isfinite(v)) return false;
  const std::map<std::string, double*> doubles{
      {"hand_friction_margin", &e.hfvc.hand_friction_margin},
      {"hand_normal_force_per_weight", &e.hfvc.hand_normal_force_per_weight},
      {"min_hand_normal_force", &e.hfvc.min_hand_normal_force},
      {"label_remaining", &e.label_remaining},
      {"pull_margin", &e.pull_margin},
      {"hand_friction", &e.hand_friction},
      {"topple_friction_slack", &e.topple_friction_slack},
      {"topple_wall_reach", &e.topple_wall_reach},
      {"slide_friction_slack", &e.slide_friction_slack},
      {"slide_wall_reach", &e.slide_wall_reach},
      {"rank_tolerance", &e.hfvc.rank_tolerance},
      {"end_clearance", &e.end_clearance},
      {"max_start_residual", &e.max_start_residual},
      {"force_improvement", &e.force_improvement},
      {"termination_grace", &e.termination_grace},
      {"side_topple_normal_force_per_weight", &e.side_topple_normal_force_per_weight},
  };
  if (const auto it = doubles.find(name); it != doubles.end()) {
    *it->second = v;
    return true;
  }
  const std::map<std::string, bool*> flags{
      {"exact_cylinder_support", &e.modes.exact_cylinder_support},
      {"update_contacts", &e.update_contacts},
  };
  if (const auto it = flags.find(name); it != flags.end() && (v == 0 || v == 1)) {
    *it->second = v != 0;
    return true;
  }
  // Splits: 0 maximal, 1 minimal.
  const std::map<std::string, HfvcSplit*> splits{{"split_slide", &e.split_slide},
                                                 {"split_push", &e.split_push},
                                                 {"split_pivot", &e.split_pivot},
                                                 {"split_topple", &e.split_topple}};
  if (const auto it = splits.find(name); it != splits.end() && (v == 0 || v == 1)) {
    *it->second = v != 0 ? HfvcSplit::kMinimal : HfvcSplit::kMaximal;
    return true;
  }
  return false;
}

struct Outcome {
  std::string type;
  ExecutionEnd end = ExecutionEnd::kRejected;
  ExecutionOutcome outcome = ExecutionOutcome::kRejected;
  bool satisfied = false, strict = false;
  double add = 0.0;
  double sim_seconds = 0.0;
  int steps = 0, failures = 0, infeasible = 0;
  int parameter = -1, force_steps = 0;
  double position_error = 0.0, rotation_error = 0.0;  // m, rad: reached vs subgoal
  double start_residual = 0.0;  // share of the weight the first step leaves unbalanced (-1: none)
  double behind = 0.0;  // −n·t̂: 1 when the hand is square behind the translation, −1 in front
  std::string object;   // catalogue name
  bool near_wall = false, cylinder = false, rotates = false;  // planar rotation or topple
};

// "no motion" → "no-motion": one word a column in --detail.
std::string dashed(std::string name) {
  std::replace(name.begin(), name.end(), ' ', '-');
  return name;
}

// One execution as one line through the workers' pipes.
void write_outcome(FILE* w, int scene, const Outcome& x) {
  std::fprintf(w, "x %d %s %d %d %d %d %.17g %.17g %d %d %d %d %d %.17g %.17g %.17g %s %d %d %d %.17g\n",
               scene, x.type.c_str(), static_cast<int>(x.end), static_cast<int>(x.outcome),
               x.satisfied ? 1 : 0, x.strict ? 1 : 0, x.add, x.sim_seconds, x.steps, x.failures,
               x.infeasible, x.parameter, x.force_steps, x.position_error, x.rotation_error,
               x.behind, x.object.c_str(), x.near_wall ? 1 : 0, x.cylinder ? 1 : 0,
               x.rotates ? 1 : 0, x.start_residual);
}

bool read_outcome(const char* line, int& scene, Outcome& x) {
  char type[64], object[64];
  int end, outcome, sat, strict, near, cylinder, rotates;
  if (std::sscanf(line, "x %d %63s %d %d %d %d %lg %lg %d %d %d %d %d %lg %lg %lg %63s %d %d %d %lg",
                  &scene, type, &end, &outcome, &sat, &strict, &x.add, &x.sim_seconds, &x.steps,
                  &x.failures, &x.infeasible, &x.parameter, &x.force_steps, &x.position_error,
                  &x.rotation_error, &x.behind, object, &near, &cylinder, &rotates,
                  &x.start_residual) != 21)
    return false;
  x.type = type;
  x.object = object;
  x.end = static_cast<ExecutionEnd>(end);
  x.outcome = static_cast<ExecutionOutcome>(outcome);
  x.satisfied = sat != 0;
  x.strict = strict != 0;
  x.near_wall = near != 0;
  x.cylinder = cylinder != 0;
  x.rotates = rotates != 0;
  return true;
}

// Whether the object (its true primitive) starts within `gap` of a wall's patch.
bool near_a_wall(const sim::Scene& scene, double gap) {
  const ObjectPrimitive truth = sim::true_primitive(scene.objects[0]);
  for (const EnvironmentPlane& plane : sim::shelf_planes(scene.shelf)) {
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

// One scene: its parameters, a seeded draw of them, one execution each.
void run_scene(std::uint64_t seed, const Options& o, std::vector<Outcome>& out, int& skipped) {
  sim::Scene scene;
  if (!sim::sample_scene(seed, {}, scene).is_ok()) {
    ++skipped;
    return;
  }
  if (!o.arm) scene.robot.urdf.clear();
  ObjectPrimitive object;
  std::vector<EnvironmentPlane> planes;
  if (o.truth) {
    object = sim::true_primitive(scene.objects[0]);
    planes = sim::shelf_planes(scene.shelf);
  } else {
    sim::SceneCapture cap;
    PerceptionResult r;
    if (!sim::capture_scene(scene, {}, cap).is_ok() ||
        !perceive(cap.fused.positions, {}, r).is_ok()) {
      ++skipped;
      return;
    }
    object = r.object;
    planes = r.planes;
  }
  std::vector<HfvcParameter> parameters;
  if (!generate_parameters(object, planes, {}, parameters).is_ok() || parameters.empty()) {
    ++skipped;
    return;
  }
  std::mt19937_64 rng(seed);
  std::vector<int> order(parameters.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::shuffle(order.begin(), order.end(), rng);
  HfvcSynthesizer synthesizer(o.execution.hfvc);
  const bool near_wall = near_a_wall(scene, 0.01);
  const int n = std::min<int>(o.per_scene, static_cast<int>(order.size()));
  for (int k = 0; k < n; ++k) {
    std::unique_ptr<sim::SimSkillRobot> robot;
    if (!sim::SimSkillRobot::create(scene, {}, robot).is_ok()) continue;
    robot->set_observed_frame(object.X_WO);
    ExecutionTask task{object, planes, parameters[order[k]], scene.objects[0].mass};
    ExecutionResult result;
    if (!execute_hfvc(task, *robot, o.execution, synthesizer, result).is_ok()) continue;
    Outcome x;
    x.type = parameter_type_name(task.parameter);
    x.end = result.end;
    x.outcome = result.outcome;
    x.satisfied = result.precondition_satisfied;
    x.strict = result.within_tolerance;
    x.add = result.add;
    x.sim_seconds = result.duration;
    x.steps = result.control_steps;
    x.failures = result.synthesis_failures;
    x.infeasible = result.infeasible_force_steps;
    x.parameter = order[k];
    x.force_steps = result.force_controlled_steps;
    x.object = scene.objects[0].name;
    x.near_wall = near_wall;
    x.cylinder = scene.objects[0].shape == sim::ObjectShape::kCylinder;
    x.rotates = task.parameter.subgoal.kind != SubgoalKind::kTranslate ||
                task.parameter.subgoal.planar_rotation != 0;
    x.position_error = result.position_error;
    x.rotation_error = result.rotation_error;
    x.start_residual = std::isnan(result.start_residual) ? -1.0 : result.start_residual;
    const Eigen::Vector3d t = task.parameter.subgoal.translation_W;
    if (t.norm() > 0)
      x.behind = -(object.X_WO.linear() * task.parameter.contact.n_O).dot(t.normalized());
    out.push_back(x);
  }
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const auto next = [&] { return i + 1 < argc ? argv[++i] : "0"; };
    if (!std::strcmp(argv[i], "--scenes")) {
      o.scenes = std::atoi(next());
    } else if (!std::strcmp(argv[i], "--per-scene")) {
      o.per_scene = std::atoi(next());
    } else if (!std::strcmp(argv[i], "--first-seed")) {
      o.first_seed = std::strtoull(next(), nullptr, 10);
    } else if (!std::strcmp(argv[i], "--threads")) {
      o.threads = std::max(1, std::atoi(next()));
    } else if (!std::strcmp(argv[i], "--truth")) {
      o.truth = true;
    } else if (!std::strcmp(argv[i], "--no-arm")) {
      o.arm = false;
    } else if (!std::strcmp(argv[i], "--detail")) {
      o.detail = true;
    } else if (!std::strcmp(argv[i], "--set") && i + 1 < argc) {
      if (!set_option(o.execution, argv[++i])) {
        std::fprintf(stderr, "bench_skill: --set %s: not NAME=NUMBER with a known NAME\n", argv[i]);
        return 2;
      }
    } else {
      std::fprintf(stderr,
                   "usage: bench_skill [--scenes N] [--per-scene K] [--first-seed S] "
                   "[--threads T] [--truth] [--no-arm] [--detail] [--set NAME=VALUE]...\n");
      return 2;
    }
  }
  // One process per --threads (independent workers): worker k runs scenes k, k + T, …, and sends
  // one line per execution, and "scene" after each scene, through a pipe.
  const bool tty = isatty(2);
  const auto t0 = Clock::now();
  std::vector<FILE*> pipes;
  std::vector<pid_t> children;
  for (int k = 0; k < o.threads; ++k) {
    int fd[2];
    if (pipe(fd) != 0) return 1;
    const pid_t pid = fork();
    if (pid == 0) {
      close(fd[0]);
      FILE* w = fdopen(fd[1], "w");
      for (int s = k; s < o.scenes; s += o.threads) {
        std::vector<Outcome> out;
        int skip = 0;
        run_scene(o.first_seed + s, o, out, skip);
        for (const Outcome& x : out) write_outcome(w, s, x);
        std::fprintf(w, "scene %d %d\n", s, skip);
        std::fflush(w);
      }
      std::fclose(w);
      _exit(0);
    }
    close(fd[1]);
    pipes.push_back(fdopen(fd[0], "r"));
    children.push_back(pid);
  }
  std::vector<std::vector<Outcome>> per_scene(o.scenes);
  int done = 0, skipped = 0;
  // Read the workers in turn, a line at a time (each writes a scene's lines at once).
  std::vector<bool> open_pipe(pipes.size(), true);
  for (int live = static_cast<int>(pipes.size()); live > 0;) {
    for (std::size_t k = 0; k < pipes.size(); ++k) {
      if (!open_pipe[k]) continue;
      char line[512];
      if (!std::fgets(line, sizeof line, pipes[k])) {
        open_pipe[k] = false;
        --live;
        continue;
      }
      int s, skip;
      Outcome x;
      if (read_outcome(line, s, x)) {
        per_scene[s].push_back(x);
      } else if (std::sscanf(line, "scene %d %d", &s, &skip) == 2) {
        skipped += skip;
        ++done;
        if (tty) {
          const double t = std::chrono::duration<double>(Clock::now() - t0).count();
          std::fprintf(stderr, "\r%d/%d scenes  %.2f scenes/s  ETA %.0f s   ", done, o.scenes,
                       done / t, (o.scenes - done) / (done / t));
        }
      }
    }
  }
  for (pid_t pid : children) waitpid(pid, nullptr, 0);
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();
  if (tty) std::fprintf(stderr, "\n");

  std::vector<Outcome> all;
  for (const auto& v : per_scene) all.insert(all.end(), v.begin(), v.end());
  if (o.detail) {
    std::printf("%-6s %5s %-14s %-17s %-17s %5s %6s %8s %8s %6s %6s %8s %7s %4s %-16s %s\n", "seed",
                "param", "type", "end", "outcome", "label", "strict", "pos mm", "rot deg", "steps",
                "force", "infeas.", "behind", "wall", "object", "start");
    for (std::size_t s = 0; s < per_scene.size(); ++s)
      for (const Outcome& x : per_scene[s])
        std::printf("%-6llu %5d %-14s %-17s %-17s %5d %6d %8.1f %8.1f %6d %6d %8d %7.2f %4d %-16s %.4f\n",
                    static_cast<unsigned long long>(o.first_seed + s), x.parameter, x.type.c_str(),
                    dashed(execution_end_name(x.end)).c_str(),
                    dashed(execution_outcome_name(x.outcome)).c_str(), x.satisfied ? 1 : 0,
                    x.strict ? 1 : 0, 1e3 * x.position_error, x.rotation_error * 180 / M_PI,
                    x.steps, x.force_steps, x.infeasible, x.behind, x.near_wall ? 1 : 0,
                    x.object.c_str(), x.start_residual);
  }
  struct Tally {
    int n = 0, executed = 0, satisfied = 0, strict = 0;
    double add = 0;
  };
  std::map<std::string, Tally> by_type, by_object, by_wall, by_case;
  std::map<std::string, std::map<ExecutionOutcome, int>> outcomes;
  std::map<std::string, int> by_end;
  Tally total;
  double sim_seconds = 0;
  long steps = 0, failures = 0, infeasible = 0;
  for (const Outcome& x : all) {
    std::vector<Tally*> tallies{&by_type[x.type], &by_object[x.object],
                                &by_wall[x.near_wall ? "near a wall" : "away from walls"], &total};
    const bool translation =
        x.type.find("push") != std::string::npos || x.type.find("slide") != std::string::npos;
    if (translation && !x.rotates && x.behind >= std::cos(25 * M_PI / 180))
      tallies.push_back(&by_case["push from behind"]);
    if (x.type == "top-slide" && !x.rotates) tallies.push_back(&by_case["top-slide, no rot."]);
    if (x.cylinder && x.type.find("topple") != std::string::npos)
      tallies.push_back(&by_case["cylinder topple"]);
    for (Tally* t : tallies) {
      ++t->n;
      if (x.end != ExecutionEnd::kRejected) ++t->executed;
      if (x.satisfied) ++t->satisfied, t->add += x.add;
      if (x.strict) ++t->strict;
    }
    ++outcomes[x.type][x.outcome];
    ++outcomes["all"][x.outcome];
    ++by_end[execution_end_name(x.end)];
    sim_seconds += x.sim_seconds;
    steps += x.steps;
    failures += x.failures;
    infeasible += x.infeasible;
  }
  std::printf(
      "%zu executions over %d scenes (%d skipped: no perception or no subgoal), %s, "
      "arm %s, %d threads\n",
      all.size(), o.scenes, skipped, o.truth ? "true primitives" : "perceived",
      o.arm ? "on" : "off", o.threads);
  std::printf(
      "wall %.1f s: %.0f executions/min; %.1f simulated s, %ld HFVC steps (%.0f steps/s), "
      "%ld failed syntheses, %ld with an infeasible force step (%.1f%% of steps)\n",
      wall, 60.0 * all.size() / wall, sim_seconds, steps, steps / wall, failures, infeasible,
      steps ? 100.0 * infeasible / steps : 0.0);
  std::printf("ends:");
  for (const auto& [end, n] : by_end) std::printf("  %s %d", end.c_str(), n);
  std::printf("\n");
  // Both labels over the executed parameters (and the label over all drawn ones); the ADD over
  // executions whose precondition label held, as Figure 8.
  const auto row = [](const std::string& name, const Tally& t) {
    const auto pct = [](int a, int b) { return b ? 100.0 * a / b : 0.0; };
    std::printf("%-20s %6d %9d %9.1f%% %9.1f%% %9.1f%% %8.1f\n", name.c_str(), t.n, t.executed,
                pct(t.satisfied, t.n), pct(t.satisfied, t.executed), pct(t.strict, t.executed),
                t.satisfied ? 1e3 * t.add / t.satisfied : 0.0);
  };
  for (const auto* table : {&by_type, &by_object, &by_wall, &by_case}) {
    std::printf("\n%-20s %6s %9s %10s %10s %10s %8s\n",
                table == &by_type     ? "type"
                : table == &by_object ? "object"
                : table == &by_wall   ? "start"
                                      : "physics allows",
                "n", "executed", "label", "of exec.", "strict", "ADD mm");
    for (const auto& [name, t] : *table) row(name, t);
    if (table != &by_case) row("all", total);
  }
  // What became of the executed parameters, per type.
  constexpr ExecutionOutcome kShown[] = {
      ExecutionOutcome::kSuccess,      ExecutionOutcome::kMostOfTheWay,
      ExecutionOutcome::kPartial,      ExecutionOutcome::kNoMotion,
      ExecutionOutcome::kLostContact,  ExecutionOutcome::kUnwantedYaw,
      ExecutionOutcome::kDidNotTopple, ExecutionOutcome::kWrongStablePose,
      ExecutionOutcome::kNoContact};
  std::printf("\n%-14s", "outcome");
  for (ExecutionOutcome c : kShown) std::printf(" %9.9s", execution_outcome_name(c));
  std::printf("\n");
  for (const auto& [type, counts] : outcomes) {
    std::printf("%-14s", type.c_str());
    for (ExecutionOutcome c : kShown) {
      const auto it = counts.find(c);
      std::printf(" %9d", it == counts.end() ? 0 : it->second);
    }
    std::printf("\n");
  }
  return 0;
}
