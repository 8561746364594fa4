// A host program that embeds pivot (docs/install.md): it samples a task (a shelf, an object and a
// goal pose for it), captures the scene with the simulated depth rig, perceives the object,
// generates the HFVC skill parameters, scores them with the shipped precondition model in this
// process, plans with the greedy real-time A*, and prints the estimate, the best parameters and
// the plan. With --dds-domain it also serves the model over Fast DDS (what `pivot serve` runs)
// and scores the same parameters through a client, as a robot stack on another machine would.
//
// Usage: pivot_host [--seed N] [--dds-domain D]
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <numeric>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "pivot/dds/client.hpp"
#include "pivot/dds/server.hpp"
#include "pivot/inference/engine.hpp"
#include "pivot/parameter_encoding.hpp"
#include "pivot/perception.hpp"
#include "pivot/planner.hpp"
#include "pivot/sim/capture.hpp"
#include "pivot/sim/skill_robot.hpp"
#include "pivot/sim/task.hpp"

namespace {

using pivot::logs::Status;

constexpr double kPi = 3.14159265358979323846;

// The installed data folder: $PIVOT_DATA_DIR when set, else where the package was found.
std::string data_dir() {
  const char* env = std::getenv("PIVOT_DATA_DIR");
  return env != nullptr && *env != '\0' ? env : PIVOT_HOST_DATA_DIR;
}

// `count` points of `xyz` (x, y, z interleaved): a seeded uniform draw, with repeats where there
// are fewer, as pivot's trainer prepares a sample.
void draw_points(std::span<const float> xyz, int count, std::mt19937_64& rng,
                 std::vector<float>& out) {
  std::uniform_int_distribution<std::size_t> pick(0, xyz.size() / 3 - 1);
  out.resize(3 * static_cast<std::size_t>(count));
  for (int i = 0; i < count; ++i) std::copy_n(&xyz[3 * pick(rng)], 3, &out[3 * i]);
}

// What the model was given and answered in one scorer call: points in the scene frame (n × 3),
// parameters (N × 12), probabilities (N).
struct ModelCall {
  std::vector<float> object_xyz, env_xyz, params, probabilities;
};

// The shipped model in this process as the planner's scorer. Keeps its last call, so that the
// same request can be sent over DDS. Move-only.
class EngineScorer final : public pivot::PreconditionScorer {
 public:
  explicit EngineScorer(std::unique_ptr<pivot::inference::Engine> engine)
      : engine_(std::move(engine)) {}
  EngineScorer(const EngineScorer&) = delete;
  EngineScorer& operator=(const EngineScorer&) = delete;

  [[nodiscard]] Status score(const pivot::PlanningScene& scene,
                             std::span<const pivot::PlannerAction> actions,
                             std::span<double> probabilities) override {
    const pivot::inference::ModelConfig& c = engine_->model().config();
    if (scene.object_xyz.empty() || scene.env_xyz.empty())
      return Status::error("scorer: a state without object or environment points");
    // The scene: the model's point counts, centred on the object points.
    ModelCall& m = last_;
    draw_points(scene.object_xyz, c.n_object_points, rng_, m.object_xyz);
    draw_points(scene.env_xyz, c.n_env_points, rng_, m.env_xyz);
    float centroid[3];
    pivot::inference::centre_scene(m.object_xyz.data(), c.n_object_points, m.env_xyz.data(),
                                   c.n_env_points, centroid);
    PIVOT_RETURN_IF_ERROR(engine_->set_scene(m.object_xyz.data(), c.n_object_points,
                                             m.env_xyz.data(), c.n_env_points));
    // The parameters (encoded by the planner), scored in batches of the engine's size.
    m.params.clear();
    for (const pivot::PlannerAction& a : actions)
      m.params.insert(m.params.end(), a.q.begin(), a.q.end());
    m.probabilities.resize(actions.size());
    const std::size_t batch = engine_->max_batch();
    for (std::size_t start = 0; start < actions.size(); start += batch) {
      const int n = static_cast<int>(std::min(batch, actions.size() - start));
      PIVOT_RETURN_IF_ERROR(engine_->score(&m.params[12 * start], n, &m.probabilities[start]));
    }
    std::copy(m.probabilities.begin(), m.probabilities.end(), probabilities.begin());
    return Status::ok();
  }
  [[nodiscard]] std::string name() const override { return "shipped model, in process"; }
  [[nodiscard]] const ModelCall& last() const { return last_; }

 private:
  std::unique_ptr<pivot::inference::Engine> engine_;
  std::mt19937_64 rng_{1};
  ModelCall last_;
};

// The same request answered by a precondition server over Fast DDS (loopback), in this process.
Status score_over_dds(std::shared_ptr<const pivot::inference::Model> model, int domain,
                      const ModelCall& call, std::vector<float>& probabilities) {
  pivot::dds::ServerOptions so;
  so.transport.domain = domain;
  so.transport.kind = pivot::dds::TransportKind::kLoopback;
  std::unique_ptr<pivot::dds::Server> server;
  PIVOT_RETURN_IF_ERROR(pivot::dds::Server::create(model, so, &server).with_context("server"));
  pivot::dds::ClientOptions co;
  co.transport = so.transport;
  std::unique_ptr<pivot::dds::Client> client;
  PIVOT_RETURN_IF_ERROR(pivot::dds::Client::create(co, &client).with_context("client"));
  PIVOT_RETURN_IF_ERROR(client->wait_for_server(10.0));
  pivot::dds::ScoreRequestView request;
  request.object_xyz = call.object_xyz;
  request.env_xyz = call.env_xyz;
  request.params = call.params;
  pivot::dds::ScoreReply reply;
  PIVOT_RETURN_IF_ERROR(client->score(request, 10.0, &reply));
  if (reply.status != pivot::dds::ReplyStatus::kOk)
    return Status::error("server: " + std::string(pivot::dds::reply_status_name(reply.status)) +
                         ": " + reply.message);
  probabilities = reply.probabilities;
  return Status::ok();
}

void print_pose(const char* label, const Eigen::Isometry3d& X_WO) {
  const Eigen::Vector3d p = X_WO.translation();
  const Eigen::Vector3d x = X_WO.linear().col(0);
  std::printf("%s (%.3f, %.3f, %.3f) m, yaw of O x %.1f deg\n", label, p.x(), p.y(), p.z(),
              std::atan2(x.y(), x.x()) * 180 / kPi);
}

Status run(std::uint64_t seed, int dds_domain) {
  const std::string data = data_dir();
  std::printf("data: %s\n", data.c_str());

  // A sampled task; its robot's URDF from the installed data (a host passes its own paths).
  pivot::sim::Task task;
  PIVOT_RETURN_IF_ERROR(pivot::sim::sample_task(seed, {}, task).with_context("task"));
  task.scene.robot.urdf = data + "/sim/panda.urdf";
  const pivot::sim::SceneObject& object = task.scene.objects[0];
  const pivot::ObjectPrimitive truth = pivot::sim::true_primitive(object);
  std::printf("task: seed %llu, %s, %.0f x %.0f x %.0f mm\n", static_cast<unsigned long long>(seed),
              object.name.c_str(), 1000 * truth.dimensions.x(), 1000 * truth.dimensions.y(),
              1000 * truth.dimensions.z());

  // What the rig sees: three depth cameras fused into one world-frame cloud.
  pivot::sim::SceneCapture capture;
  PIVOT_RETURN_IF_ERROR(pivot::sim::capture_scene(task.scene, {}, capture).with_context("capture"));

  // Perception: the shelf's planes and the object's primitive.
  pivot::PerceptionOptions po;
  po.merge_object_clusters = true;  // the task's scene holds one object
  pivot::PerceptionResult seen;
  PIVOT_RETURN_IF_ERROR(
      pivot::perceive(capture.fused.positions, po, seen).with_context("perceive"));
  const pivot::PrimitiveError e = pivot::compare_primitives(seen.object, truth);
  std::printf(
      "perceived: %s, %zu points, %zu planes; position error %.1f mm, rotation error %.1f "
      "deg, largest dimension error %.1f mm\n",
      seen.object.type == pivot::PrimitiveType::kCuboid ? "cuboid" : "cylinder",
      seen.object_indices.size(), seen.planes.size(), 1000 * e.position_error,
      e.rotation_error * 180 / kPi, 1000 * e.max_dimension_error);

  // The planning problem: the estimate, its points, the goal in the estimate's axis labelling.
  pivot::PlanningProblem problem;
  problem.object = seen.object;
  problem.planes = seen.planes;
  for (int i : seen.object_indices)
    problem.object_xyz.insert(problem.object_xyz.end(), capture.fused.positions[i].data(),
                              capture.fused.positions[i].data() + 3);
  for (int i : seen.environment_indices)
    problem.env_xyz.insert(problem.env_xyz.end(), capture.fused.positions[i].data(),
                           capture.fused.positions[i].data() + 3);
  problem.X_WO_goal = pivot::goal_in_primitive_frame(seen.object, truth.dimensions, task.X_WO_goal);
  print_pose("start:", seen.object.X_WO);
  print_pose("goal: ", problem.X_WO_goal);

  // The HFVC parameters of the estimate, and those the hand has room to approach.
  std::vector<pivot::HfvcParameter> all;
  PIVOT_RETURN_IF_ERROR(pivot::generate_parameters(seen.object, seen.planes, {}, all));
  const pivot::sim::FingertipSpec tip = pivot::sim::skill_fingertip();
  pivot::HfvcActionGenerator generator(0.5 * tip.box_size.z(),
                                       0.5 * tip.box_size.head<2>().minCoeff());
  generator.set_execution({}, object.mass);
  generator.set_goal(problem.X_WO_goal);
  std::vector<pivot::PlannerAction> actions;
  PIVOT_RETURN_IF_ERROR(generator.actions(seen.object, seen.planes, 0, actions));
  std::printf("parameters: %zu generated, %zu with room for the hand\n", all.size(),
              actions.size());

  // The shipped precondition model, in this process.
  const std::string model_path = data + "/models/precondition_skill_medium.pvw";
  std::shared_ptr<const pivot::inference::Model> model;
  PIVOT_RETURN_IF_ERROR(pivot::inference::Model::load(model_path, &model).with_context(model_path));
  std::unique_ptr<pivot::inference::Engine> engine;
  PIVOT_RETURN_IF_ERROR(pivot::inference::Engine::create(model, {}, &engine));
  EngineScorer scorer(std::move(engine));

  // Every parameter scored at the perceived state; the five likeliest.
  const Eigen::Vector3d p_W_centroid = pivot::centroid_of_points(problem.object_xyz);
  for (pivot::PlannerAction& a : actions)
    a.q = pivot::encode_parameter(seen.object, a.hfvc, p_W_centroid);
  const pivot::PlanningScene scene{.object = seen.object,
                                   .planes = seen.planes,
                                   .object_xyz = problem.object_xyz,
                                   .env_xyz = problem.env_xyz,
                                   .p_W_centroid = p_W_centroid};
  std::vector<double> p(actions.size());
  PIVOT_RETURN_IF_ERROR(scorer.score(scene, actions, p));
  std::vector<std::size_t> order(actions.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p[a] > p[b]; });
  for (std::size_t k = 0; k < std::min<std::size_t>(5, order.size()); ++k) {
    const pivot::HfvcParameter& h = actions[order[k]].hfvc;
    std::printf("best %zu: p = %.3f %s, subgoal slot %d, contact face %d\n", k + 1, p[order[k]],
                pivot::parameter_type_name(h).c_str(), h.subgoal.slot, h.contact.face);
  }

  // The same scores from a server over Fast DDS.
  if (dds_domain >= 0) {
    const std::vector<float>& local = scorer.last().probabilities;
    std::vector<float> remote;
    PIVOT_RETURN_IF_ERROR(
        score_over_dds(model, dds_domain, scorer.last(), remote).with_context("dds"));
    if (remote.size() != local.size())
      return Status::error("dds: " + std::to_string(remote.size()) + " probabilities for " +
                           std::to_string(local.size()) + " parameters");
    double diff = 0;
    for (std::size_t i = 0; i < remote.size(); ++i)
      diff = std::max(diff, std::abs(static_cast<double>(remote[i]) - local[i]));
    std::printf("dds: %zu probabilities from the server, largest difference %.2g\n", remote.size(),
                diff);
  }

  // The plan: greedy real-time A* over the parameters, scored by the model.
  pivot::PlanResult plan;
  PIVOT_RETURN_IF_ERROR(pivot::plan(problem, generator, scorer, {}, plan));
  std::printf("plan: %s, %zu actions, %zu states expanded, %d parameters scored\n",
              pivot::plan_outcome_name(plan.outcome), plan.path.size(), plan.expansion_order.size(),
              plan.scored);
  for (std::size_t k = 0; k < plan.path.size(); ++k) {
    const pivot::PlanNode& node = plan.nodes[plan.path[k]];
    std::printf("  %zu. %s p = %.3f, ", k + 1, pivot::parameter_type_name(node.action.hfvc).c_str(),
                node.probability);
    print_pose("to", node.X_WO);
  }
  return Status::ok();
}

}  // namespace

int main(int argc, char** argv) {
  std::uint64_t seed = 2;
  int dds_domain = -1;
  for (int i = 1; i < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--seed" && i + 1 < argc) {
      seed = std::strtoull(argv[i + 1], nullptr, 10);
    } else if (flag == "--dds-domain" && i + 1 < argc) {
      dds_domain = std::atoi(argv[i + 1]);
    } else {
      std::fprintf(stderr, "usage: pivot_host [--seed N] [--dds-domain D]\n");
      return 2;
    }
  }
  if (const Status s = run(seed, dds_domain); !s.is_ok()) {
    std::fprintf(stderr, "pivot_host: error: %s\n", s.message().c_str());
    return 1;
  }
  return 0;
}
