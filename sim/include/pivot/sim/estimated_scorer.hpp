// The paper's Est-Primitive baseline as a planner scorer: each HFVC action is executed in pivot's
// contact engine on the *estimated* world (the state's primitive, the perceived environment
// planes as boards) before anything is chosen, and its probability is whether that simulated
// execution reached the action's subgoal under the skill's strict label (1 or 0). A model-based
// alternative to the learned precondition: it knows the estimate's geometry exactly but nothing
// of what the estimate got wrong (docs/planner.md).
//
// Frames and units: world W, metres, kilograms, seconds.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pivot/hfvc_execution.hpp"
#include "pivot/planner.hpp"
#include "pivot/sim/physics.hpp"

namespace pivot::sim {

struct EstimatedScorerOptions {
  // What the simulated executions use: the skill's own execution options (the time limit is
  // time_limit below), the object's mass (the skill is given the same), the friction defaults.
  ExecutionOptions execution;
  double mass = 0.3;        // kg
  double time_limit = 3.0;  // s of HFVC execution per simulated action
  // Each perceived plane becomes a static board this thick behind it, its patch grown by margin
  // on every side (perceived patches end where the points do).
  double board_thickness = 0.02;  // m
  double board_margin = 0.02;     // m
};

// Copyable. Not thread-safe: one planner at a time.
class EstimatedPrimitiveScorer final : public PreconditionScorer {
 public:
  explicit EstimatedPrimitiveScorer(EstimatedScorerOptions options = {});
  // Errors: an action that is not a scored HFVC action, no floor among the planes, a primitive the
  // engine cannot build, the engine's errors.
  [[nodiscard]] Status score(const PlanningScene& scene, std::span<const PlannerAction> actions,
                             std::span<double> probabilities) override;
  [[nodiscard]] std::string name() const override { return "est-primitive"; }
  // Simulated executions so far, and of them those that reached their subgoal.
  [[nodiscard]] std::uint64_t executions() const { return executions_; }
  [[nodiscard]] std::uint64_t reached() const { return reached_; }

 private:
  EstimatedScorerOptions options_;
  std::uint64_t executions_ = 0, reached_ = 0;
};

// The estimated world: one static board behind each plane (floor material for the floor, wall
// for the rest) and the primitive as the one dynamic body (body 0) at its pose. Errors: a
// degenerate primitive or plane, no floor.
[[nodiscard]] Status estimated_world(const ObjectPrimitive& object,
                                     std::span<const EnvironmentPlane> planes, double mass,
                                     const EstimatedScorerOptions& options, PhysicsModel& out);

}  // namespace pivot::sim
