// The precondition model in this process as the planner's scorer: the SIMD PointNet++ engine
// (inference/) on the state's points, a seeded subset of the model's point counts drawn per call as
// the trainer draws them, centred as the trainer centres them (docs/planner.md).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pivot/planner.hpp"

namespace pivot::inference {
class Engine;
}

namespace pivot::tools {

// Move-only (it owns the engine).
class EngineScorer final : public PreconditionScorer {
 public:
  // Loads the weight file. Errors: those of loading and validating it, a model whose parameter
  // input is not the 12 floats of encode_parameter, bad thread counts.
  [[nodiscard]] static logs::Status create(const std::string& weights_path, int threads,
                                           std::uint64_t seed, std::unique_ptr<EngineScorer>& out);
  ~EngineScorer() override;
  EngineScorer(const EngineScorer&) = delete;
  EngineScorer& operator=(const EngineScorer&) = delete;

  // Errors: an action that is not scored HFVC, too few points (none), the engine's.
  [[nodiscard]] logs::Status score(const PlanningScene& scene,
                                   std::span<const PlannerAction> actions,
                                   std::span<double> probabilities) override;
  [[nodiscard]] std::string name() const override { return name_; }
  [[nodiscard]] bool has_dynamics() const override;
  // The model's dynamics head (dx, dy, dyaw per action). Errors: as score(), a model without it.
  [[nodiscard]] logs::Status score_dynamics(const PlanningScene& scene,
                                            std::span<const PlannerAction> actions,
                                            std::span<double> probabilities,
                                            std::span<std::array<double, 3>> deltas) override;

 private:
  EngineScorer() = default;
  [[nodiscard]] logs::Status run(const PlanningScene& scene, std::span<const PlannerAction> actions,
                                 std::span<double> probabilities,
                                 std::span<std::array<double, 3>> deltas);
  std::unique_ptr<inference::Engine> engine_;
  std::string name_;
  std::uint64_t seed_ = 1, calls_ = 0;
  std::vector<float> object_, env_, params_, p_, dyn_;
};

// The model's input for one planning state, as the trainer prepares a sample (prepare_input): a
// seeded uniform subset of n_object and n_env points (drawn with repeats when there are fewer),
// both moved so that the chosen object points' centroid is the origin. Errors: no points.
[[nodiscard]] logs::Status model_scene(const PlanningScene& scene, int n_object, int n_env,
                                       std::uint64_t seed, std::vector<float>& object_xyz,
                                       std::vector<float>& env_xyz);

// The model the planner uses by default: the one shipped in inference/models.
[[nodiscard]] std::string default_model_path();

// The model the last successful EngineScorer::create in this process loaded, for the run's log
// (pivot.RunInfo): its path, the SHA-256 of the file and the engine's kernel path. All empty
// before one was loaded.
struct LoadedModel {
  std::string path, sha256, isa;
};
[[nodiscard]] const LoadedModel& loaded_model();

}  // namespace pivot::tools
