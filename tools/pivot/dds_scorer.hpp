// A running precondition server (`pivot serve`, inference/dds) as the planner's scorer: each
// expanded state's points prepared as the in-process scorer prepares them (model_scene) and sent
// with all its HFVC parameters in one request. Only in `pivot-run` (`pivot run --server`), so that
// `pivot` itself does not link Fast DDS.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pivot/planner.hpp"

namespace pivot::dds {
class Client;
}

namespace pivot::tools {

struct DdsScorerOptions {
  int domain = 0;
  std::string transport = "udp";              // udp, shm, loopback
  double wait_s = 10;                         // for a server to match at start
  double timeout_s = 10;                      // for each reply
  int object_points = 256, env_points = 256;  // the served model's (the shipped model's)
  std::uint64_t seed = 1;
  // The served model has the dynamics head (planner mode dyn): score_dynamics is offered, and a
  // reply without its deltas is an error.
  bool dynamics = false;
};

// Move-only (it owns the client and its participant).
class DdsScorer final : public PreconditionScorer {
 public:
  // Errors: bad options (named), no server within wait_s ("no precondition server matched on
  // domain D within T s").
  [[nodiscard]] static logs::Status create(const DdsScorerOptions& options,
                                           std::unique_ptr<DdsScorer>& out);
  ~DdsScorer() override;
  DdsScorer(const DdsScorer&) = delete;
  DdsScorer& operator=(const DdsScorer&) = delete;

  // Errors: a timeout, a reply that is an error or of the wrong length, an action that is not HFVC.
  [[nodiscard]] logs::Status score(const PlanningScene& scene,
                                   std::span<const PlannerAction> actions,
                                   std::span<double> probabilities) override;
  [[nodiscard]] std::string name() const override { return name_; }
  [[nodiscard]] bool has_dynamics() const override { return options_.dynamics; }
  [[nodiscard]] logs::Status score_dynamics(const PlanningScene& scene,
                                            std::span<const PlannerAction> actions,
                                            std::span<double> probabilities,
                                            std::span<std::array<double, 3>> deltas) override;

 private:
  DdsScorer() = default;
  [[nodiscard]] logs::Status run(const PlanningScene& scene, std::span<const PlannerAction> actions,
                                 std::span<double> probabilities,
                                 std::span<std::array<double, 3>> deltas);
  std::unique_ptr<dds::Client> client_;
  DdsScorerOptions options_;
  std::string name_;
  std::uint64_t calls_ = 0;
  std::vector<float> object_, env_, params_;
};

}  // namespace pivot::tools
