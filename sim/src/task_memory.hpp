// The task loop's memory of failed HFVC skills as a scorer wrapper (task_run.cpp; tested in
// test_task.cpp).
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <span>
#include <string>
#include <vector>

#include "pivot/hfvc_execution.hpp"
#include "pivot/logs/status.hpp"
#include "pivot/planner.hpp"
#include "pivot/skill_parameters.hpp"

namespace pivot::sim {

// The task's scorer with the loop's memory of HFVC skills that missed their subgoal: an action like
// a failed one (its start within 3 cm and 15°, its contact point within 2 cm, its motion from the
// start within 2 cm and 15°) has its probability halved, once per such failure. The model scores a
// state from one perception; a skill that failed from there will likely fail again, and the
// planner should look elsewhere before it tries again. Two failures say more than where the hand
// was: a skill that left the object where it was (no motion) says its subgoal cannot be reached
// from there, so every action into that subgoal (motion within 1 cm and 10°) from the same start
// is halved, wherever it touches; a topple that did not tip the object (it slid, or stayed) says
// the object does not tip that way, so every topple turning it the same way (within 15°) from a
// start within 5 cm is halved, wherever it touches.
class RememberingScorer final : public PreconditionScorer {
 public:
  explicit RememberingScorer(PreconditionScorer& inner) : inner_(inner) {}
  enum class Kind { kMissed, kNoMotion, kDidNotTopple };
  void remember(const Eigen::Isometry3d& X_WO_start, const Eigen::Vector3d& contact_W,
                const Eigen::Isometry3d& X_WO_subgoal, Kind kind = Kind::kMissed) {
    failed_.push_back({X_WO_start, contact_W, X_WO_subgoal * X_WO_start.inverse(), kind});
  }
  logs::Status score(const PlanningScene& scene, std::span<const PlannerAction> actions,
                     std::span<double> probabilities) override {
    PIVOT_RETURN_IF_ERROR(inner_.score(scene, actions, probabilities));
    discount(scene, actions, probabilities);
    return logs::Status::ok();
  }
  logs::Status score_dynamics(const PlanningScene& scene, std::span<const PlannerAction> actions,
                              std::span<double> probabilities,
                              std::span<std::array<double, 3>> deltas) override {
    PIVOT_RETURN_IF_ERROR(inner_.score_dynamics(scene, actions, probabilities, deltas));
    discount(scene, actions, probabilities);
    return logs::Status::ok();
  }
  [[nodiscard]] std::string name() const override { return inner_.name(); }
  [[nodiscard]] bool has_dynamics() const override { return inner_.has_dynamics(); }

 private:
  struct Failure {
    Eigen::Isometry3d X_WO_start;
    Eigen::Vector3d contact_W;
    Eigen::Isometry3d motion_W;  // subgoal · start⁻¹
    Kind kind = Kind::kMissed;
  };
  void discount(const PlanningScene& scene, std::span<const PlannerAction> actions,
                std::span<double> probabilities) const {
    if (failed_.empty()) return;
    constexpr double kTurn = 15 * M_PI / 180;
    const Eigen::Isometry3d& X_WO = scene.object.X_WO;
    // The failures that started near this state (the state is the same for every action here;
    // the comparison's ADD over a cylinder's turns is not cheap).
    std::vector<const Failure*> near;
    for (const Failure& f : failed_) {
      const double radius = f.kind == Kind::kDidNotTopple ? 0.05 : 0.03;
      if ((X_WO.translation() - f.X_WO_start.translation()).norm() > radius) continue;
      const PoseComparison start = compare_object_poses(scene.object, X_WO, f.X_WO_start);
      if (start.rotation_error <= kTurn) near.push_back(&f);
    }
    if (near.empty()) return;
    for (std::size_t i = 0; i < actions.size(); ++i) {
      const PlannerAction& a = actions[i];
      if (a.kind != ActionKind::kHfvc) continue;
      const Eigen::Vector3d contact_W = X_WO * a.hfvc.contact.p_OC;
      const Eigen::Isometry3d motion = a.hfvc.subgoal.X_WO * X_WO.inverse();
      for (const Failure* pf : near) {
        const Failure& f = *pf;
        const double turn =
            Eigen::AngleAxisd(motion.linear().transpose() * f.motion_W.linear()).angle();
        const double shift = (motion.translation() - f.motion_W.translation()).norm();
        const bool like_contact = (contact_W - f.contact_W).norm() <= 0.02;
        bool like = like_contact && shift <= 0.02 && turn <= kTurn;
        if (f.kind == Kind::kNoMotion)
          like = like || ((X_WO.translation() - f.X_WO_start.translation()).norm() <= 0.01 &&
                          shift <= 0.01 && turn <= 10 * M_PI / 180);
        if (f.kind == Kind::kDidNotTopple)
          like = like || (a.hfvc.motion == MotionType::kTopple && turn <= kTurn);
        if (like) probabilities[i] *= 0.5;
      }
    }
  }
  PreconditionScorer& inner_;
  std::vector<Failure> failed_;
};

}  // namespace pivot::sim
