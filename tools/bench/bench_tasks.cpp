// The task suite (docs/planner.md): seeded tasks (sim::sample_task: start and goal in the middle or
// at a wall, same or another stable pose, the segments of the paper's Figure 13) run through the
// closed loop in each planner mode; per mode the task success rate, planning time per round (wall
// clock, median and mean), plan length, skills executed and replans, overall and per segment.
// Tasks run on --jobs worker processes (fork; each task is independent and seeded, so the table
// does not depend on the job count, only the times do). Mode dyn scores with --dyn-model, else
// --model, which must have the dynamics head.
//
//   bench_tasks [--tasks N] [--first-seed S] [--modes full,no-pc,...] [--model FILE.pvw]
//               [--no-params-model FILE.pvw] [--dyn-model FILE.pvw] [--jobs J] [--truth]
//               [--max-skills K]
//               [--softmax-temperature T] [--path-cost-weight W] [--failure-penalty C]
//               [--min-goal-probability P] [--path-probability] [--overhang-limit S]
//               [--topple-edge-margin M] [--termination-grace S] [--force-improvement F]
//               [--revisit-penalty R]
//               [--no-goal-subgoal] [--goal-topples] [--retry-failed] [--detail]
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "engine_scorer.hpp"
#include "pivot/sim/task.hpp"

namespace {

using namespace pivot;
using Clock = std::chrono::steady_clock;

struct Options {
  int tasks = 200, jobs = 2, max_skills = 10;
  std::uint64_t first_seed = 1;
  std::vector<std::string> modes = {"full", "no-pc"};
  std::string model, no_params_model, dyn_model;
  bool truth = false, detail = false, goal_subgoal = true, goal_topples = false;
  bool avoid_failed = true;  // --retry-failed: offer a parameter that did not move the object again
  double temperature = PlannerOptions{}.softmax_temperature;
  double path_cost_weight = PlannerOptions{}.path_cost_weight;
  double min_goal_probability = PlannerOptions{}.min_goal_probability;
  double failure_penalty = PlannerOptions{}.failure_penalty;
  bool path_probability = PlannerOptions{}.path_probability;
  double overhang_limit = sim::TaskRunOptions{}.overhang_limit;
  double topple_edge_margin = sim::TaskRunOptions{}.topple_edge_margin;
  double termination_grace = ExecutionOptions{}.termination_grace;  // s, B.3's grace after contact
  double force_improvement = ExecutionOptions{}.force_improvement;  // N, growth that is progress
  double revisit_penalty = PlannerOptions{}.revisit_penalty;        // per earlier visit
};

// One task's figures, as a line of text between processes.
struct Row {
  std::uint64_t seed = 0;
  int start_wall = 0, goal_wall = 0, same_pose = 1, success = 0, skills = 0, rounds = 0,
      replans = 0, error = 0;
  double plan_length = 0, plan_seconds_sum = 0, position_error = 0, rotation_error = 0;
  std::vector<double> plan_seconds;
  int cylinder = 0;  // the object's primitive
  // Every executed skill as "type:reached" (reached: 1 where it reached its subgoal).
  std::vector<std::string> skill_tags;
  std::string end;
};

std::string encode(const Row& r) {
  std::ostringstream s;
  s << r.seed << ' ' << r.start_wall << ' ' << r.goal_wall << ' ' << r.same_pose << ' ' << r.success
    << ' ' << r.skills << ' ' << r.rounds << ' ' << r.replans << ' ' << r.error << ' '
    << r.plan_length << ' ' << r.position_error << ' ' << r.rotation_error << ' '
    << r.plan_seconds.size();
  for (double t : r.plan_seconds) s << ' ' << t;
  s << ' ' << r.cylinder << ' ' << r.skill_tags.size();
  for (const std::string& t : r.skill_tags) s << ' ' << t;
  s << ' ' << (r.end.empty() ? "-" : r.end) << '\n';
  return s.str();
}

bool decode(const std::string& line, Row& r) {
  std::istringstream s(line);
  std::size_t n = 0;
  s >> r.seed >> r.start_wall >> r.goal_wall >> r.same_pose >> r.success >> r.skills >> r.rounds >>
      r.replans >> r.error >> r.plan_length >> r.position_error >> r.rotation_error >> n;
  r.plan_seconds.resize(n);
  for (double& t : r.plan_seconds) s >> t;
  s >> r.cylinder >> n;
  r.skill_tags.resize(n);
  for (std::string& t : r.skill_tags) s >> t;
  std::getline(s >> std::ws, r.end);
  return static_cast<bool>(s) || s.eof();
}

Row run_one(std::uint64_t seed, const std::string& mode, const Options& o) {
  Row row;
  row.seed = seed;
  sim::Task task;
  if (!sim::sample_task(seed, {}, task).is_ok()) {
    row.error = 1, row.end = "sampling failed";
    return row;
  }
  row.start_wall = task.start_near_wall, row.goal_wall = task.goal_near_wall,
  row.same_pose = task.same_stable_pose;
  sim::TaskRunOptions ro;
  if (!sim::parse_planner_mode(mode, ro.mode).is_ok()) std::exit(2);
  ro.truth = o.truth;
  ro.max_skills = o.max_skills;
  ro.goal_subgoals = o.goal_subgoal;
  ro.goal_topples = o.goal_topples;
  ro.avoid_failed = o.avoid_failed;
  ro.planner.softmax_temperature = o.temperature;
  ro.planner.path_cost_weight = o.path_cost_weight;
  ro.planner.min_goal_probability = o.min_goal_probability;
  ro.planner.failure_penalty = o.failure_penalty;
  ro.planner.path_probability = o.path_probability;
  ro.overhang_limit = o.overhang_limit;
  ro.topple_edge_margin = o.topple_edge_margin;
  ro.execution.termination_grace = o.termination_grace;
  ro.execution.force_improvement = o.force_improvement;
  ro.planner.revisit_penalty = o.revisit_penalty;
  ro.planner.seed = seed;
  std::unique_ptr<tools::EngineScorer> model;
  FeasibleScorer feasible;
  PreconditionScorer* scorer = &feasible;
  if (ro.mode != sim::PlannerMode::kNoPc && ro.mode != sim::PlannerMode::kEstPrimitive) {
    std::string path = o.model.empty() ? tools::default_model_path() : o.model;
    if (ro.mode == sim::PlannerMode::kNoParams) path = o.no_params_model;
    if (ro.mode == sim::PlannerMode::kDyn && !o.dyn_model.empty()) path = o.dyn_model;
    if (const logs::Status s = tools::EngineScorer::create(path, 1, seed, model); !s.is_ok()) {
      std::fprintf(stderr, "bench_tasks: %s\n", s.message().c_str());
      std::exit(2);
    }
    scorer = model.get();
  }
  sim::TaskResult r;
  if (const logs::Status s = sim::run_task(task, ro, *scorer, nullptr, r); !s.is_ok()) {
    row.error = 1, row.end = "error: " + s.message();
    return row;
  }
  row.success = r.success, row.skills = r.skills_executed, row.rounds = r.rounds,
  row.replans = r.replans, row.end = r.end;
  row.plan_seconds = r.planning_seconds;
  row.cylinder =
      !task.scene.objects.empty() && task.scene.objects[0].shape == sim::ObjectShape::kCylinder;
  for (const sim::TaskSkill& k : r.skills)
    if (!k.before_motion) {
      // A cylinder's topple by where it turns the can: onto an end (/up) or its side (/down).
      std::string type = k.type;
      if (row.cylinder && type.ends_with("-topple"))
        type += std::abs(k.subgoal_W.linear().col(2).z()) > 0.7 ? "/up" : "/down";
      row.skill_tags.push_back(type + (k.subgoal_reached ? ":1" : k.no_motion ? ":n" : ":0"));
    }
  if (!r.plan_lengths.empty())
    row.plan_length = std::accumulate(r.plan_lengths.begin(), r.plan_lengths.end(), 0.0) /
                      static_cast<double>(r.plan_lengths.size());
  row.position_error = r.position_error, row.rotation_error = r.rotation_error;
  return row;
}

// Runs every task of a mode on o.jobs processes, each taking every jobs-th task, one line per task
// back through a pipe.
std::vector<Row> run_mode(const std::string& mode, const Options& o) {
  std::vector<int> fds;
  std::vector<pid_t> pids;
  std::fflush(stdout);  // a child must not inherit (and print again) what is buffered
  for (int j = 0; j < o.jobs; ++j) {
    int fd[2];
    if (pipe(fd) != 0) std::exit(2);
    const pid_t pid = fork();
    if (pid == 0) {
      close(fd[0]);
      for (int i = j; i < o.tasks; i += o.jobs) {
        const std::string line = encode(run_one(o.first_seed + i, mode, o));
        if (write(fd[1], line.data(), line.size()) < 0) _exit(3);
      }
      close(fd[1]);
      _exit(0);
    }
    close(fd[1]);
    fds.push_back(fd[0]);
    pids.push_back(pid);
  }
  std::vector<Row> rows;
  std::vector<std::string> partial(fds.size());
  const auto t0 = Clock::now();
  const bool tty = isatty(2);
  int open = static_cast<int>(fds.size());
  while (open > 0) {
    fd_set set;
    FD_ZERO(&set);
    int top = -1;
    for (int fd : fds)
      if (fd >= 0) FD_SET(fd, &set), top = std::max(top, fd);
    if (select(top + 1, &set, nullptr, nullptr, nullptr) < 0) continue;
    for (std::size_t k = 0; k < fds.size(); ++k) {
      if (fds[k] < 0 || !FD_ISSET(fds[k], &set)) continue;
      char buf[4096];
      const ssize_t n = read(fds[k], buf, sizeof buf);
      if (n <= 0) {
        close(fds[k]);
        fds[k] = -1;
        --open;
        continue;
      }
      partial[k].append(buf, static_cast<std::size_t>(n));
      for (std::size_t nl; (nl = partial[k].find('\n')) != std::string::npos;) {
        Row r;
        if (decode(partial[k].substr(0, nl), r)) rows.push_back(r);
        partial[k].erase(0, nl + 1);
        if (o.detail) {
          // Then each executed skill as type:end (1 reached, n no motion, 0 otherwise).
          std::string skills;
          for (const std::string& t : r.skill_tags) skills += " " + t;
          std::printf(
              "%-6s task %4llu  %s  %-16s skills %2d rounds %2d  error %6.1f mm %5.1f deg  %s %s "
              "|%s\n",
              mode.c_str(), static_cast<unsigned long long>(r.seed), r.success ? "ok  " : "fail",
              r.end.c_str(), r.skills, r.rounds, r.position_error * 1e3,
              r.rotation_error * 180 / M_PI, r.cylinder ? "cylinder" : "cuboid",
              r.same_pose ? "same-pose" : "other-pose", skills.c_str());
        }
        if (tty) {
          const double s = std::chrono::duration<double>(Clock::now() - t0).count();
          const double rate = static_cast<double>(rows.size()) / s;
          std::fprintf(stderr, "\r%s: %zu/%d tasks  %.2f tasks/s  ETA %.0f s   ", mode.c_str(),
                       rows.size(), o.tasks, rate,
                       (o.tasks - static_cast<double>(rows.size())) / rate);
        }
      }
    }
  }
  for (pid_t pid : pids) {
    int status = 0;
    waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      std::fprintf(stderr, "\nbench_tasks: a worker failed (status %d)\n", status);
      std::exit(2);
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  std::sort(rows.begin(), rows.end(), [](const Row& a, const Row& b) { return a.seed < b.seed; });
  return rows;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

void summarise(const std::string& mode, const std::vector<Row>& rows) {
  struct Acc {
    int n = 0, ok = 0, skills = 0, replans = 0, errors = 0;
    double length = 0;
    std::vector<double> seconds;
  };
  std::map<std::string, Acc> seg;
  std::map<std::string, int> ends;
  const auto add = [](Acc& a, const Row& r) {
    ++a.n;
    a.ok += r.success;
    a.skills += r.skills;
    a.replans += r.replans;
    a.errors += r.error;
    a.length += r.plan_length;
    a.seconds.insert(a.seconds.end(), r.plan_seconds.begin(), r.plan_seconds.end());
  };
  int unsampled = 0;
  for (const Row& r : rows) {
    if (r.end == "sampling failed") {  // not a task: counted apart
      ++unsampled;
      continue;
    }
    add(seg["all"], r);
    const std::string where =
        std::string(r.start_wall ? "wall" : "middle") + " -> " + (r.goal_wall ? "wall" : "middle");
    add(seg[where], r);
    add(seg[r.same_pose ? "same stable pose" : "other stable pose"], r);
    add(seg[std::string(r.cylinder ? "cylinder" : "cuboid") + (r.same_pose ? ", same" : ", other")],
        r);
    ++ends[r.end];
  }
  std::printf("\nmode %s: %zu tasks%s\n", mode.c_str(), rows.size() - unsampled,
              unsampled ? (" (" + std::to_string(unsampled) + " seeds gave no task)").c_str() : "");
  std::printf("  %-18s %5s %8s %10s %10s %8s %8s %8s\n", "segment", "tasks", "success",
              "plan s med", "plan s mean", "length", "skills", "replans");
  for (const char* key : {"all", "middle -> middle", "middle -> wall", "wall -> middle",
                          "wall -> wall", "same stable pose", "other stable pose", "cuboid, same",
                          "cuboid, other", "cylinder, same", "cylinder, other"}) {
    auto it = seg.find(key);
    if (it == seg.end()) continue;
    const Acc& a = it->second;
    const double mean = a.seconds.empty()
                            ? 0
                            : std::accumulate(a.seconds.begin(), a.seconds.end(), 0.0) /
                                  static_cast<double>(a.seconds.size());
    std::printf("  %-18s %5d %7.1f%% %10.3f %10.3f %8.2f %8.2f %8.2f\n", key, a.n,
                100.0 * a.ok / std::max(1, a.n), median(a.seconds), mean,
                a.length / std::max(1, a.n), static_cast<double>(a.skills) / std::max(1, a.n),
                static_cast<double>(a.replans) / std::max(1, a.n));
  }
  std::printf("  ends:");
  for (const auto& [end, n] : ends) std::printf("  %s %d", end.c_str(), n);
  std::printf("\n");
  // Executed skills by type and primitive: how many, the share that reached the subgoal and the
  // share that left the object where it was.
  std::map<std::string, std::array<int, 6>> by_type;
  for (const Row& r : rows)
    for (const std::string& tag : r.skill_tags) {
      const std::size_t colon = tag.rfind(':');
      auto& c = by_type[tag.substr(0, colon)];
      const std::string end = tag.substr(colon + 1);
      c[3 * r.cylinder] += 1;
      c[3 * r.cylinder + 1] += end == "1";
      c[3 * r.cylinder + 2] += end == "n";
    }
  std::printf("  %-18s %8s %8s %8s %8s %8s %8s\n", "skill", "cuboid", "reached", "no move",
              "cylinder", "reached", "no move");
  for (const auto& [type, c] : by_type)
    std::printf("  %-18s %8d %7.0f%% %7.0f%% %8d %7.0f%% %7.0f%%\n", type.c_str(), c[0],
                100.0 * c[1] / std::max(1, c[0]), 100.0 * c[2] / std::max(1, c[0]), c[3],
                100.0 * c[4] / std::max(1, c[3]), 100.0 * c[5] / std::max(1, c[3]));
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // --detail lines as they come, also into a file
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_tasks: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--tasks")
      o.tasks = std::atoi(next().c_str());
    else if (a == "--first-seed")
      o.first_seed = std::strtoull(next().c_str(), nullptr, 10);
    else if (a == "--modes")
      o.modes = split(next());
    else if (a == "--model")
      o.model = next();
    else if (a == "--no-params-model")
      o.no_params_model = next();
    else if (a == "--dyn-model")
      o.dyn_model = next();
    else if (a == "--jobs")
      o.jobs = std::atoi(next().c_str());
    else if (a == "--max-skills")
      o.max_skills = std::atoi(next().c_str());
    else if (a == "--softmax-temperature")
      o.temperature = std::atof(next().c_str());
    else if (a == "--path-cost-weight")
      o.path_cost_weight = std::atof(next().c_str());
    else if (a == "--topple-edge-margin")
      o.topple_edge_margin = std::atof(next().c_str());
    else if (a == "--termination-grace")
      o.termination_grace = std::atof(next().c_str());
    else if (a == "--force-improvement")
      o.force_improvement = std::atof(next().c_str());
    else if (a == "--revisit-penalty")
      o.revisit_penalty = std::atof(next().c_str());
    else if (a == "--overhang-limit")
      o.overhang_limit = std::atof(next().c_str());
    else if (a == "--path-probability")
      o.path_probability = true;
    else if (a == "--failure-penalty")
      o.failure_penalty = std::atof(next().c_str());
    else if (a == "--min-goal-probability")
      o.min_goal_probability = std::atof(next().c_str());
    else if (a == "--truth")
      o.truth = true;
    else if (a == "--no-goal-subgoal")
      o.goal_subgoal = false;
    else if (a == "--goal-topples")
      o.goal_topples = true;
    else if (a == "--retry-failed")
      o.avoid_failed = false;
    else if (a == "--detail")
      o.detail = true;
    else {
      std::fprintf(stderr, "bench_tasks: unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (o.tasks < 1 || o.jobs < 1 || o.max_skills < 1) {
    std::fprintf(stderr, "bench_tasks: --tasks, --jobs and --max-skills must be at least 1\n");
    return 2;
  }
  for (const std::string& m : o.modes) {
    sim::PlannerMode mode;
    if (const logs::Status s = sim::parse_planner_mode(m, mode); !s.is_ok()) {
      std::fprintf(stderr, "bench_tasks: %s\n", s.message().c_str());
      return 2;
    }
    if (mode == sim::PlannerMode::kNoParams && o.no_params_model.empty()) {
      std::fprintf(stderr, "bench_tasks: mode no-params needs --no-params-model\n");
      return 2;
    }
  }
  std::printf(
      "bench_tasks: %d tasks from seed %llu, %d jobs, at most %d skills, %s, softmax T %.2f, path "
      "cost weight %.2f, failure penalty %.2f, goal edges p >= %.2f, overhang <= %.2f, topple edge "
      "margin %.3f m, termination grace %.2f s, force improvement %.2f N, revisit penalty "
      "%.2f%s%s%s\n",
      o.tasks, static_cast<unsigned long long>(o.first_seed), o.jobs, o.max_skills,
      o.truth ? "truth" : "perceived", o.temperature, o.path_cost_weight, o.failure_penalty,
      o.min_goal_probability, o.overhang_limit, o.topple_edge_margin, o.termination_grace,
      o.force_improvement, o.revisit_penalty, o.path_probability ? ", p along the path" : "",
      o.goal_subgoal ? "" : ", no goal-directed subgoal",
      o.goal_topples ? ", goal-directed topples" : "");
  std::fflush(stdout);
  for (const std::string& m : o.modes) summarise(m, run_mode(m, o));
  return 0;
}
