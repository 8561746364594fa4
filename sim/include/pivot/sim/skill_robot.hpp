// The simulated robot for HFVC skills: core's SkillRobot interface over the contact engine (the
// fingertip driven by the execution law, the Panda following by IK), with the object's pose fed
// back from the simulator's truth, optionally with perception-like noise. Also the shelf's planes
// in perception's terms (with capture.hpp's true_primitive, the scene's ground truth), for tests
// and for runs that skip perception.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "pivot/hfvc_execution.hpp"
#include "pivot/perception.hpp"
#include "pivot/sim/physics.hpp"
#include "pivot/sim/scene.hpp"

namespace pivot::sim {

// Dynamic mode by default: objects that tip over fall at the speed gravity gives them, and the
// fingertip follows its reference with the drive's own time constant (in the quasi-dynamic mode
// the step's mass term m/h adds to the damping and the hand lags by ~0.2 s).
inline PhysicsOptions skill_physics_options() {
  PhysicsOptions options;
  options.inertia = true;
  return options;
}

// The fingertip of skills: a 2 cm × 2 cm × 1 cm patch (about a Panda finger pad), pressed flat.
// (A 1.6 cm patch could not hold a 0.2 kg box from turning when pushed 1.5 cm off its centre.)
inline FingertipSpec skill_fingertip() {
  FingertipSpec spec;
  spec.shape = ShapeType::kHull;
  spec.box_size = Eigen::Vector3d(0.02, 0.02, 0.01);
  return spec;
}

struct SimSkillRobotOptions {
  PhysicsOptions physics = skill_physics_options();
  FingertipSpec fingertip = skill_fingertip();
  bool with_arm = true;         // the scene's robot follows the fingertip (if it has one)
  double position_noise = 0.0;  // m, standard deviation per axis of the fed-back position
  double rotation_noise = 0.0;  // rad, standard deviation per axis of the fed-back rotation
  std::uint64_t seed = 1;       // of the noise
};

// One object of a scene in the engine, with the fingertip. Not copyable (the engine's state is
// large and a copy would be a second robot); movable only through the unique_ptr it is made in.
class SimSkillRobot final : public SkillRobot {
 public:
  // Builds the world of `scene` (its first object is the one observed). Errors: those of
  // build_physics_model, a scene without objects.
  [[nodiscard]] static Status create(const Scene& scene, const SimSkillRobotOptions& options,
                                     std::unique_ptr<SimSkillRobot>& out);
  // Builds it on a world made by hand (estimated_scorer.hpp's estimated world): `world` without a
  // fingertip (options' is added, parked 0.5 m above the object) and without an arm
  // (options.with_arm is ignored); `object_body` is the observed one. Errors: a world that has a
  // fingertip already, a body index out of range, the fingertip's.
  [[nodiscard]] static Status create(PhysicsModel world, int object_body,
                                     const SimSkillRobotOptions& options,
                                     std::unique_ptr<SimSkillRobot>& out);

  // The frame the observations are given in: the perceived primitive's frame O at the start
  // (X_WO_perceived), tied rigidly to the simulated body from now on. Without a call, the
  // scene object's own frame.
  void set_observed_frame(const Eigen::Isometry3d& X_WO_perceived);

  [[nodiscard]] double control_period() const override;
  [[nodiscard]] double hand_radius() const override;
  [[nodiscard]] double hand_patch_half_size() const override;
  [[nodiscard]] Status place_hand(const Eigen::Vector3d& p_WH,
                                  const Eigen::Vector3d& approach_W) override;
  [[nodiscard]] Status command(const HfvcCommand& command) override;
  [[nodiscard]] Status step() override;
  [[nodiscard]] Status observe(HandObservation& out) override;

  [[nodiscard]] const PhysicsModel& model() const { return model_; }
  [[nodiscard]] const PhysicsData& data() const { return data_; }
  [[nodiscard]] int object_body() const { return object_body_; }
  // The object's true pose in the observed frame (no noise).
  [[nodiscard]] Eigen::Isometry3d true_X_WO() const;

 private:
  SimSkillRobot() = default;

  PhysicsModel model_;
  PhysicsData data_;
  int object_body_ = 0;
  Eigen::Isometry3d X_BO_ = Eigen::Isometry3d::Identity();  // observed frame in the body's
  SimSkillRobotOptions options_;
  std::mt19937_64 rng_;
};

// The shelf's inner faces as environment planes (floor first, then walls), with their patches.
[[nodiscard]] std::vector<EnvironmentPlane> shelf_planes(const Shelf& shelf);

}  // namespace pivot::sim
