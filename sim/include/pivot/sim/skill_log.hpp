// One HFVC skill execution in the simulator, recorded: every control step the engine's world
// ("/sim/world", foxglove.SceneUpdate with contacts, forces and the command's directions) and
// state ("/sim/state", pivot.SimState) and the executor's view ("/skill/step", pivot.HfvcStep);
// the subgoal as a ghost box ("/skill/subgoal", foxglove.SceneUpdate) first; the parameter, the
// contact mode and the outcome ("/skill/result", pivot.SkillResult) last. Log time is the
// simulated time plus t0_ns, so the same inputs write the same bytes.
#pragma once

#include <cstdint>

#include "pivot/hfvc_execution.hpp"
#include "pivot/sim/skill_robot.hpp"

namespace pivot::logs {
class Recorder;
}

namespace pivot::sim {

// Runs execute_hfvc on `robot` and logs it to `recorder` (nothing is logged when it is null).
// parameter_index names the parameter in the log. Errors: those of execute_hfvc and of writing.
[[nodiscard]] Status execute_and_log(const ExecutionTask& task, int parameter_index,
                                     SimSkillRobot& robot, const ExecutionOptions& options,
                                     HfvcSynthesizer& synthesizer, logs::Recorder* recorder,
                                     std::uint64_t t0_ns, ExecutionResult& result);

}  // namespace pivot::sim
