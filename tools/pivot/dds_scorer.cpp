// The precondition server as the planner's scorer (dds_scorer.hpp).
#include "dds_scorer.hpp"

#include "engine_scorer.hpp"
#include "pivot/dds/client.hpp"

namespace pivot::tools {

using logs::Status;

DdsScorer::~DdsScorer() = default;

Status DdsScorer::create(const DdsScorerOptions& o, std::unique_ptr<DdsScorer>& out) {
  if (o.object_points < 1 || o.env_points < 1)
    return Status::error("server scorer: point counts must be positive");
  if (!(o.wait_s > 0) || !(o.timeout_s > 0))
    return Status::error("server scorer: the wait and the timeout must be positive seconds");
  dds::ClientOptions co;
  co.transport.domain = o.domain;
  PIVOT_RETURN_IF_ERROR(dds::parse_transport(o.transport, &co.transport.kind));
  std::unique_ptr<DdsScorer> s(new DdsScorer());
  PIVOT_RETURN_IF_ERROR(dds::Client::create(co, &s->client_));
  PIVOT_RETURN_IF_ERROR(s->client_->wait_for_server(o.wait_s));
  dds::ServerHealth health;
  s->name_ = "server";
  if (s->client_->server_health(&health))
    s->name_ +=
        " " + health.server_id + " (" + health.model_name + " " + health.model_version + ")";
  s->options_ = o;
  out = std::move(s);
  return Status::ok();
}

Status DdsScorer::score(const PlanningScene& scene, std::span<const PlannerAction> actions,
                        std::span<double> probabilities) {
  return run(scene, actions, probabilities, {});
}

Status DdsScorer::score_dynamics(const PlanningScene& scene, std::span<const PlannerAction> actions,
                                 std::span<double> probabilities,
                                 std::span<std::array<double, 3>> deltas) {
  if (!options_.dynamics)
    return Status::error("server scorer: not set up for a model with a dynamics head");
  if (deltas.size() != actions.size())
    return Status::error("server scorer: as many deltas as actions are needed");
  return run(scene, actions, probabilities, deltas);
}

Status DdsScorer::run(const PlanningScene& scene, std::span<const PlannerAction> actions,
                      std::span<double> probabilities, std::span<std::array<double, 3>> deltas) {
  if (actions.size() != probabilities.size())
    return Status::error("server scorer: as many outputs as actions are needed");
  PIVOT_RETURN_IF_ERROR(model_scene(scene, options_.object_points, options_.env_points,
                                    options_.seed * 0x9E3779B97F4A7C15ull + ++calls_, object_,
                                    env_));
  params_.clear();
  for (std::size_t i = 0; i < actions.size(); ++i) {
    if (actions[i].kind != ActionKind::kHfvc)
      return Status::error("server scorer: action " + std::to_string(i) +
                           " is not an HFVC parameter (the model scores only those)");
    params_.insert(params_.end(), actions[i].q.begin(), actions[i].q.end());
  }
  dds::ScoreRequestView request;
  request.object_xyz = object_;
  request.env_xyz = env_;
  request.params = params_;
  request.param_dim = 12;
  dds::ScoreReply reply;
  PIVOT_RETURN_IF_ERROR(client_->score(request, options_.timeout_s, &reply));
  if (reply.status != dds::ReplyStatus::kOk)
    return Status::error("server scorer: the server answered: " + reply.message);
  if (reply.probabilities.size() != actions.size())
    return Status::error("server scorer: " + std::to_string(reply.probabilities.size()) +
                         " probabilities for " + std::to_string(actions.size()) + " parameters");
  if (!deltas.empty() && reply.dynamics.size() != 3 * actions.size())
    return Status::error("server scorer: the reply has " + std::to_string(reply.dynamics.size()) +
                         " dynamics values for " + std::to_string(actions.size()) +
                         " parameters (does the served model have the dynamics head?)");
  for (std::size_t i = 0; i < actions.size(); ++i) {
    probabilities[i] = reply.probabilities[i];
    if (!deltas.empty())
      for (int k = 0; k < 3; ++k) deltas[i][k] = reply.dynamics[3 * i + k];
  }
  return Status::ok();
}

}  // namespace pivot::tools
