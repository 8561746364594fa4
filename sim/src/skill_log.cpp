// Recording one HFVC skill execution (skill_log.hpp).
#include "pivot/sim/skill_log.hpp"

#include <cmath>

#include "foxglove/SceneUpdate.pb.h"
#include "pivot/HfvcStep.pb.h"
#include "pivot/SkillResult.pb.h"
#include "pivot/foxglove_convert.hpp"
#include "pivot/logs/recorder.hpp"
#include "pivot/sim/physics_log.hpp"

namespace pivot::sim {
namespace {

template <typename Container, typename Vector>
void put(Container* out, const Vector& v) {
  for (int i = 0; i < v.size(); ++i) out->Add(v[i]);
}

std::uint64_t log_time(double t, std::uint64_t t0_ns) {
  return t0_ns + static_cast<std::uint64_t>(std::llround(t * 1e9));
}

pivot::HfvcStep step_message(const ExecutionStep& s, std::uint64_t t_ns) {
  pivot::HfvcStep m;
  set_timestamp(m.mutable_timestamp(), t_ns);
  const HandObservation& o = *s.observation;
  m.set_time(o.time);
  m.set_phase(s.approach ? "approach" : "hfvc");
  set_pose(m.mutable_object_pose(), o.X_WO);
  put(m.mutable_hand_position(), o.p_WH);
  put(m.mutable_measured_wrench(), o.wrench_W);
  m.set_n_velocity(s.command->n_velocity);
  for (int r = 0; r < 6; ++r)
    for (int c = 0; c < 6; ++c) m.add_command_basis(s.command->T(r, c));
  put(m.mutable_command_magnitudes(), s.command->eta);
  if (s.report) {
    const HfvcStepReport& r = *s.report;
    put(m.mutable_object_twist_desired(), r.V_WO_desired);
    put(m.mutable_object_twist(), r.V_WO);
    put(m.mutable_hand_twist(), r.V_WH);
    m.set_n_force(r.n_force);
    put(m.mutable_force_direction(), r.force_direction);
    m.set_force_magnitude(r.force_magnitude);
    put(m.mutable_contact_forces(), r.lambda);
    m.set_position_error(r.position_error);
    m.set_rotation_error(r.rotation_error);
    m.set_solver_iterations(r.iterations);
    m.set_solver_status(r.solver_status);
  }
  if (s.synthesis && !s.synthesis->is_ok()) m.set_synthesis_error(s.synthesis->message());
  return m;
}

// The subgoal as a translucent ghost of the primitive.
foxglove::SceneUpdate subgoal_message(const ExecutionTask& task, std::uint64_t t_ns) {
  foxglove::SceneUpdate u;
  auto* e = u.add_entities();
  set_timestamp(e->mutable_timestamp(), t_ns);
  e->set_frame_id("world");
  e->set_id("subgoal");
  add_primitive(e, task.object, task.parameter.subgoal.X_WO, 0.2, 0.8, 0.3, 0.35);
  return u;
}

pivot::SkillResult result_message(const ExecutionTask& task, int index, const ExecutionResult& r,
                                  std::uint64_t t_ns) {
  pivot::SkillResult m;
  set_timestamp(m.mutable_timestamp(), t_ns);
  m.set_parameter_index(index);
  m.set_parameter_type(parameter_type_name(task.parameter));
  m.set_subgoal_slot(task.parameter.subgoal.slot);
  set_pose(m.mutable_subgoal_pose(), task.parameter.subgoal.X_WO);
  put(m.mutable_contact_point(), task.parameter.contact.p_OC);
  put(m.mutable_contact_normal(), task.parameter.contact.n_O);
  m.set_primitive(task.object.type == PrimitiveType::kCuboid ? "cuboid" : "cylinder");
  put(m.mutable_dimensions(), task.object.dimensions);
  set_pose(m.mutable_start_pose(), r.X_WO_start);
  for (const EnvironmentContact& c : r.contacts) {
    auto* e = m.add_contacts();
    put(e->mutable_position(), c.p_W);
    put(e->mutable_normal(), c.n_W);
    e->set_friction(c.mu);
    e->set_mode(contact_mode_name(c.mode));
  }
  m.set_end(execution_end_name(r.end));
  m.set_reason(r.reason);
  m.set_precondition_satisfied(r.precondition_satisfied);
  set_pose(m.mutable_reached_pose(), r.X_WO_reached);
  m.set_position_error(r.position_error);
  m.set_rotation_error(r.rotation_error);
  m.set_add(r.add);
  m.set_same_stable_pose(r.same_stable_pose);
  m.set_duration(r.duration);
  m.set_approach_duration(r.approach_duration);
  m.set_control_steps(r.control_steps);
  m.set_force_controlled_steps(r.force_controlled_steps);
  m.set_synthesis_failures(r.synthesis_failures);
  m.set_within_tolerance(r.within_tolerance);
  m.set_outcome(execution_outcome_name(r.outcome));
  m.set_start_position_error(r.start_position_error);
  m.set_start_rotation_error(r.start_rotation_error);
  m.set_start_add(r.start_add);
  m.set_contact_lost_steps(r.contact_lost_steps);
  m.set_infeasible_force_steps(r.infeasible_force_steps);
  return m;
}

}  // namespace

Status execute_and_log(const ExecutionTask& task, int parameter_index, SimSkillRobot& robot,
                       const ExecutionOptions& options, HfvcSynthesizer& synthesizer,
                       logs::Recorder* recorder, std::uint64_t t0_ns, ExecutionResult& result) {
  if (recorder == nullptr) return execute_hfvc(task, robot, options, synthesizer, result);
  const std::uint64_t t_start = log_time(robot.data().time, t0_ns);
  PIVOT_RETURN_IF_ERROR(recorder->write("/skill/subgoal", subgoal_message(task, t_start), t_start));
  PIVOT_RETURN_IF_ERROR(log_physics_state(*recorder, robot.model(), robot.data(), true, t0_ns));
  // Logging errors cannot leave the observer; the first one is kept and returned.
  Status log_status;
  const ExecutionObserver observer = [&](const ExecutionStep& s) {
    if (!log_status.is_ok()) return;
    const std::uint64_t t = log_time(s.observation->time, t0_ns);
    log_status = recorder->write("/skill/step", step_message(s, t), t);
    if (log_status.is_ok())
      log_status = log_physics_state(*recorder, robot.model(), robot.data(), false, t0_ns);
  };
  PIVOT_RETURN_IF_ERROR(execute_hfvc(task, robot, options, synthesizer, result, observer));
  PIVOT_RETURN_IF_ERROR(log_status);
  const std::uint64_t t_end = log_time(robot.data().time, t0_ns);
  return recorder->write("/skill/result", result_message(task, parameter_index, result, t_end),
                         t_end);
}

}  // namespace pivot::sim
