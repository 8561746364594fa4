// The in-process precondition scorer (engine_scorer.hpp).
#include "engine_scorer.hpp"

#include <algorithm>
#include <random>

#include "pivot/inference/default_model.hpp"
#include "pivot/inference/engine.hpp"
#include "pivot/logs/sha256.hpp"

namespace pivot::tools {

using logs::Status;

namespace {

// `count` points of `src` (x, y, z interleaved): a uniform subset, repeated draws when there are
// fewer (as the trainer's prepare_input draws them).
void choose(std::span<const float> src, int count, std::mt19937_64& rng, float* dst) {
  const int n = static_cast<int>(src.size() / 3);
  std::vector<int> order(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) order[i] = i;
  const int take = std::min(n, count);
  for (int i = 0; i < take; ++i)
    std::swap(order[i], order[std::uniform_int_distribution<int>(i, n - 1)(rng)]);
  for (int i = 0; i < count; ++i) {
    const int k = i < take ? order[i] : order[std::uniform_int_distribution<int>(0, n - 1)(rng)];
    std::copy_n(&src[3 * static_cast<std::size_t>(k)], 3, dst + 3 * i);
  }
}

}  // namespace

Status model_scene(const PlanningScene& scene, int n_object, int n_env, std::uint64_t seed,
                   std::vector<float>& object_xyz, std::vector<float>& env_xyz) {
  if (scene.object_xyz.size() < 3 || scene.env_xyz.size() < 3)
    return Status::error("scorer: the state has no object or no environment points");
  object_xyz.resize(3 * static_cast<std::size_t>(n_object));
  env_xyz.resize(3 * static_cast<std::size_t>(n_env));
  std::mt19937_64 rng(seed);
  choose(scene.object_xyz, n_object, rng, object_xyz.data());
  choose(scene.env_xyz, n_env, rng, env_xyz.data());
  float centroid[3];
  inference::centre_scene(object_xyz.data(), n_object, env_xyz.data(), n_env, centroid);
  return Status::ok();
}

std::string default_model_path() { return inference::default_model_path(); }

namespace {

LoadedModel& last_loaded() {
  static LoadedModel model;
  return model;
}

}  // namespace

const LoadedModel& loaded_model() { return last_loaded(); }

EngineScorer::~EngineScorer() = default;

Status EngineScorer::create(const std::string& path, int threads, std::uint64_t seed,
                            std::unique_ptr<EngineScorer>& out) {
  std::shared_ptr<const inference::Model> model;
  PIVOT_RETURN_IF_ERROR(inference::Model::load(path, &model).with_context("model " + path));
  if (model->config().param_dim != 12)
    return Status::error("model " + path + ": its parameter input has " +
                         std::to_string(model->config().param_dim) +
                         " floats, the planner's encoding 12");
  inference::EngineOptions eo;
  eo.threads = threads;
  eo.max_batch = 256;
  std::unique_ptr<EngineScorer> s(new EngineScorer());
  PIVOT_RETURN_IF_ERROR(
      inference::Engine::create(model, eo, &s->engine_).with_context("model " + path));
  s->name_ = "model " + model->config().version;
  s->seed_ = seed;
  LoadedModel loaded{path, "", inference::isa_name(s->engine_->isa())};
  PIVOT_RETURN_IF_ERROR(logs::sha256_file(path, loaded.sha256).with_context("model"));
  last_loaded() = std::move(loaded);
  out = std::move(s);
  return Status::ok();
}

bool EngineScorer::has_dynamics() const { return engine_->model().config().dynamics_head; }

Status EngineScorer::score(const PlanningScene& scene, std::span<const PlannerAction> actions,
                           std::span<double> probabilities) {
  return run(scene, actions, probabilities, {});
}

Status EngineScorer::score_dynamics(const PlanningScene& scene,
                                    std::span<const PlannerAction> actions,
                                    std::span<double> probabilities,
                                    std::span<std::array<double, 3>> deltas) {
  if (!has_dynamics()) return Status::error("engine scorer: " + name_ + " has no dynamics head");
  if (deltas.size() != actions.size())
    return Status::error("engine scorer: as many deltas as actions are needed");
  return run(scene, actions, probabilities, deltas);
}

Status EngineScorer::run(const PlanningScene& scene, std::span<const PlannerAction> actions,
                         std::span<double> probabilities, std::span<std::array<double, 3>> deltas) {
  if (actions.size() != probabilities.size())
    return Status::error("engine scorer: as many outputs as actions are needed");
  const bool dynamics = !deltas.empty();
  const inference::ModelConfig& c = engine_->model().config();
  PIVOT_RETURN_IF_ERROR(model_scene(scene, c.n_object_points, c.n_env_points,
                                    seed_ * 0x9E3779B97F4A7C15ull + ++calls_, object_, env_));
  PIVOT_RETURN_IF_ERROR(
      engine_->set_scene(object_.data(), c.n_object_points, env_.data(), c.n_env_points));
  const int max_batch = engine_->max_batch();
  for (std::size_t start = 0; start < actions.size();
       start += static_cast<std::size_t>(max_batch)) {
    const int n = static_cast<int>(std::min<std::size_t>(max_batch, actions.size() - start));
    params_.resize(12 * static_cast<std::size_t>(n));
    p_.resize(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      const PlannerAction& a = actions[start + i];
      if (a.kind != ActionKind::kHfvc)
        return Status::error("engine scorer: action " + std::to_string(start + i) +
                             " is not an HFVC parameter (the model scores only those)");
      std::copy(a.q.begin(), a.q.end(), params_.begin() + 12 * i);
    }
    dyn_.resize(dynamics ? 3 * static_cast<std::size_t>(n) : 0);
    PIVOT_RETURN_IF_ERROR(
        engine_->score(params_.data(), n, p_.data(), nullptr, dynamics ? dyn_.data() : nullptr));
    for (int i = 0; i < n; ++i) {
      probabilities[start + i] = p_[i];
      if (dynamics)
        for (int k = 0; k < 3; ++k)
          deltas[start + i][k] = dyn_[3 * static_cast<std::size_t>(i) + k];
    }
  }
  return Status::ok();
}

}  // namespace pivot::tools
