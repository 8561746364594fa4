// The skill run of `pivot skill` and of the main job (cmd_skill.cpp): perceive the scene (or take
// its truth), generate the HFVC parameters, pick one (options.parameter, or the best-looking: a
// push into the shelf from the face behind the motion, at a low front contact whose approach has
// room), execute it in the contact engine and log it from t0_ns (recorder may be null).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "pivot/hfvc_execution.hpp"

namespace pivot::sim {
struct Scene;
}  // namespace pivot::sim

namespace pivot::logs {
class Recorder;
}  // namespace pivot::logs

namespace pivot::tools {

struct SkillRunOptions {
  int parameter = -1;
  bool truth = false;
  double position_noise = 0.0, rotation_noise = 0.0;  // m, rad
  double time_limit = 6.0;                            // s
  std::string png_dir;                                // the end state's debug image, if set
  const PerceptionResult* perceived = nullptr;  // use this estimate instead of perceiving again
  bool list_only = false;  // prepare_skill: no error when no parameter's approach has room
};
struct SkillOutcome {
  ObjectPrimitive object;
  std::vector<EnvironmentPlane> planes;
  std::vector<HfvcParameter> parameters;
  int index = -1;
  ExecutionResult result;
  std::string image;
};
void prepare_skill(const pivot::sim::Scene& scene, const SkillRunOptions& options,
                   SkillOutcome& out);
SkillOutcome run_skill(const pivot::sim::Scene& scene, const SkillRunOptions& options,
                       pivot::logs::Recorder* recorder, std::uint64_t t0_ns);
void print_skill_outcome(const SkillOutcome& outcome);
// The most appealing parameter (docs/skills.md, "Best-looking") whose approach has room and, when
// `reachable` is given, for which it returns true; -1 when none.
int best_looking_parameter(const std::vector<HfvcParameter>& parameters,
                           const ObjectPrimitive& object,
                           const std::vector<EnvironmentPlane>& planes,
                           const std::function<bool(const HfvcParameter&)>& reachable = {});

}  // namespace pivot::tools
