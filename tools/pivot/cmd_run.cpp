// `pivot run`: the closed task loop (docs/planner.md) on a sampled task (--seed) or a task file:
// perceive, plan with the greedy real-time A* over the precondition model's scores, execute the
// plan's first skill in the contact engine, perceive and plan again, until the goal, the skill
// limit or no plan; everything logged to MCAP.
#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>

#include "commands.hpp"
#include "engine_scorer.hpp"
#ifdef PIVOT_RUN_WITH_DDS
#include "dds_scorer.hpp"
#endif
#include "pivot/logs/recorder.hpp"
#include "pivot/sim/task.hpp"

namespace pivot::tools {

namespace {

void check(const logs::Status& s, const std::string& what) {
  if (!s.is_ok()) throw CommandError(what + ": " + s.message());
}

}  // namespace

void run_task_command(const TaskCommandArgs& a) {
  sim::Task task;
  if (!a.task_file.empty())
    check(sim::load_task(a.task_file, task), "task");
  else
    check(sim::sample_task(a.seed, {}, task), "sampling a task");
  if (!a.save_task.empty()) check(sim::save_task(task, a.save_task), "saving the task");
  sim::TaskRunOptions o;
  check(sim::parse_planner_mode(a.mode, o.mode), "run");
  o.planner.budget = a.budget;
  o.planner.softmax_temperature = a.softmax_temperature;
  o.planner.path_cost_weight = a.path_cost_weight;
  o.planner.seed = task.scene.seed;
  o.max_skills = a.max_skills;
  o.truth = a.truth;
  o.goal_topples = a.goal_topples;
  o.png_dir = a.png_dir;
  o.report = [](const std::string& line) { std::printf("%s\n", line.c_str()); };
  std::unique_ptr<EngineScorer> model;
  FeasibleScorer feasible;
  PreconditionScorer* scorer = &feasible;
  const bool learned =
      o.mode != sim::PlannerMode::kNoPc && o.mode != sim::PlannerMode::kEstPrimitive;
  if (!learned && (a.server || !a.model.empty()))
    throw CommandError(std::string("run: mode ") + sim::planner_mode_name(o.mode) +
                       " uses no model (--model and --server do not apply)");
#ifdef PIVOT_RUN_WITH_DDS
  std::unique_ptr<DdsScorer> served;
  if (a.server && learned) {
    if (!a.model.empty()) throw CommandError("run: --model and --server exclude each other");
    DdsScorerOptions so;
    so.domain = a.domain;
    so.transport = a.transport;
    so.wait_s = a.server_wait;
    so.timeout_s = a.server_timeout;
    so.seed = task.scene.seed;
    so.dynamics = o.mode == sim::PlannerMode::kDyn;
    check(DdsScorer::create(so, served), "run: server");
    scorer = served.get();
  } else
#else
  if (a.server) throw CommandError("run: --server needs pivot-run (built with pivot)");
#endif
      if (learned) {
    const std::string path = a.model.empty() ? default_model_path() : a.model;
    check(EngineScorer::create(path, a.threads, task.scene.seed, model), "run");
    scorer = model.get();
  }
  const sim::SceneObject& obj = task.scene.objects[0];
  const Eigen::Vector3d& p0 = obj.X_WO.translation();
  const Eigen::Vector3d& pg = task.X_WO_goal.translation();
  std::printf(
      "task: %s from (%.3f %.3f %.3f) to (%.3f %.3f %.3f); start %s, goal %s, %s stable pose\n",
      obj.name.c_str(), p0.x(), p0.y(), p0.z(), pg.x(), pg.y(), pg.z(),
      task.start_near_wall ? "at a wall" : "in the middle",
      task.goal_near_wall ? "at a wall" : "in the middle",
      task.same_stable_pose ? "same" : "another");
  std::printf("planner: mode %s, scorer %s, budget %.0f s, at most %d skills\n",
              sim::planner_mode_name(o.mode),
              o.mode == sim::PlannerMode::kEstPrimitive
                  ? "est-primitive (each action simulated on the estimate)"
                  : scorer->name().c_str(),
              o.planner.budget, o.max_skills);
  logs::Recorder rec;
  open_run_log(rec, a.out, "pivot run", task.scene.seed);
  sim::TaskResult r;
  const logs::Status s = sim::run_task(task, o, *scorer, &rec, r);
  const logs::Status closed = rec.close();
  check(s, "run");
  check(closed, "log");
  std::printf("task %s: %s (%s); %d skills executed", r.success ? "succeeded" : "failed",
              r.end.c_str(), r.reason.c_str(), r.skills_executed);
  if (r.skills.size() > static_cast<std::size_t>(r.skills_executed))
    std::printf(" (%zu more found blocked before moving)",
                r.skills.size() - static_cast<std::size_t>(r.skills_executed));
  std::printf(", %d planning rounds; final error %.1f mm, %.1f deg\n", r.rounds,
              r.position_error * 1e3, r.rotation_error * 180 / M_PI);
  for (const std::string& image : r.images) std::printf("debug image: %s\n", image.c_str());
  std::printf("wrote %s\n", a.out.c_str());
}

void add_run_command(CLI::App& app) {
  auto a = std::make_shared<TaskCommandArgs>();
  CLI::App* run = app.add_subcommand(
      "run", "Plan and execute a task in the shelf (perceive, plan, act, replan) and log it");
  run->add_option("--seed", a->seed, "seed of the sampled task")->capture_default_str();
  run->add_option("--task", a->task_file, "task file (JSON: scene and goal) instead of --seed");
  run->add_option("--save-task", a->save_task, "write the task to this file");
  run->add_option("--mode", a->mode,
                  "full, no-pc, no-params, only-pick-place, no-replan, dyn (a --model with the "
                  "dynamics head), est-primitive (each action simulated on the estimate)")
      ->capture_default_str();
  run->add_option("--model", a->model, "precondition weights (.pvw; default: the shipped model)");
  run->add_option("--threads", a->threads, "threads of the model")->capture_default_str();
  run->add_option("--budget", a->budget, "planning budget per round, seconds")
      ->capture_default_str();
  run->add_option("--max-skills", a->max_skills, "skills executed at most")->capture_default_str();
  run->add_option("--softmax-temperature", a->softmax_temperature,
                  "temperature of the same-subgoal pruning draw")
      ->capture_default_str();
  run->add_option("--path-cost-weight", a->path_cost_weight,
                  "states ordered by weight·g + h (1: A*; 0: greedy on the heuristic)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  run->add_flag("--truth", a->truth, "plan on the true object and shelf instead of perceiving");
  run->add_flag("--goal-topples", a->goal_topples,
                "also offer slides to where a quarter turn lands the object on a goal in another "
                "stable pose, and that turn");
  run->add_flag("--server", a->server,
                "score with a running `pivot serve` instead of in process (runs pivot-run)");
  run->add_option("--domain", a->domain, "DDS domain of the server")->capture_default_str();
  run->add_option("--transport", a->transport, "udp, shm or loopback")->capture_default_str();
  run->add_option("--server-wait", a->server_wait, "seconds to wait for the server to match")
      ->capture_default_str();
  run->add_option("--server-timeout", a->server_timeout, "seconds to wait for each reply")
      ->capture_default_str();
  run->add_option("--out,-o", a->out, "MCAP log to write")->capture_default_str();
  run->add_option("--png-dir", a->png_dir, "write a debug image of each planning round here");
  run->callback([a] { run_task_command(*a); });
}

}  // namespace pivot::tools
