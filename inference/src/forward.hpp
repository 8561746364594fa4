// Internal: the engine's scene set-up and forward pass (forward.cpp).
#pragma once

#include "model_data.hpp"

namespace pivot::inference::internal {

// Sizes every scene and workspace buffer for the model (called once at Engine::create).
void allocate_buffers(EngineData& e);

// Sampling, grouping and the parameter-independent layer work for the points in s.xyz / s.flag,
// using ws's buffers as scratch.
void prepare_scene(const EngineData& e, SceneData& s, ThreadWorkspace& ws);

// Outputs of a score call (probabilities required, the others may be null).
struct ScoreCall {
  const float* params = nullptr;
  float* probabilities = nullptr;
  float* logits = nullptr;
  float* dynamics = nullptr;
};

// Scores parameters [begin, end) of `call` against scene `s` on workspace `ws`.
void score_range(const EngineData& e, const SceneData& s, ThreadWorkspace& ws,
                 const ScoreCall& call, int begin, int end);

// Scores samples [begin, end) of `call`, sample i against its own clouds (object_xyz + i * n_object
// * 3, env_xyz likewise), prepared in ws.scene; SA3 and the head still run in blocks of kBlock.
void score_samples_range(const EngineData& e, ThreadWorkspace& ws, const ScoreCall& call,
                         const float* object_xyz, const float* env_xyz, int begin, int end);

}  // namespace pivot::inference::internal
