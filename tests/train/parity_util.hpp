// Shared by the training tests: prepared inputs from the generated dataset, torch's eval-mode
// probabilities, and the engine's probabilities for the same inputs (same points, same indices).
#pragma once

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "pivot/inference/engine.hpp"
#include "pivot/train/synthetic.hpp"
#include "pivot/train/torch_model.hpp"

namespace pivot::train::testing {

// `count` prepared inputs drawn from a generated dataset (several parameters per scene).
inline std::vector<NetInput> prepared_inputs(const inference::ModelConfig& config, int count,
                                             std::uint64_t seed) {
  set_up_torch_runtime();  // as the trainer runs torch
  SyntheticOptions o;
  o.seed = seed;
  o.params_per_scene = 5;
  o.scenes = (count + o.params_per_scene - 1) / o.params_per_scene;
  const std::vector<Sample> samples = make_synthetic_samples(o);
  std::vector<NetInput> out(static_cast<std::size_t>(count));
  std::mt19937_64 rng(seed);
  for (int i = 0; i < count; ++i)
    prepare_input(samples[static_cast<std::size_t>(i)], config, rng, out[i]);
  return out;
}

// Eval-mode sigmoid(logit) of the torch network, in batches of 10 (activations stay under glibc's
// mmap threshold).
inline std::vector<float> torch_probabilities(PointNet& net, const std::vector<NetInput>& inputs) {
  torch::NoGradGuard no_grad;
  net->eval();
  std::vector<float> out;
  for (std::size_t first = 0; first < inputs.size(); first += 10) {
    const std::size_t n = std::min<std::size_t>(10, inputs.size() - first);
    const torch::Tensor p =
        torch::sigmoid(net->forward(make_batch(inputs, first, n, net->config)).logit).contiguous();
    out.insert(out.end(), p.data_ptr<float>(), p.data_ptr<float>() + n);
  }
  return out;
}

// The engine's probabilities for inputs [0, count), each as its own scene (score_samples).
inline std::vector<float> engine_probabilities(const inference::WeightFile& weights,
                                               inference::Isa isa,
                                               const std::vector<NetInput>& inputs,
                                               std::size_t count) {
  std::shared_ptr<const inference::Model> model;
  const logs::Status ms = inference::Model::create(weights, &model);
  EXPECT_TRUE(ms.is_ok()) << ms.message();
  if (!ms.is_ok()) return {};
  inference::EngineOptions options;
  options.isa = isa;
  options.max_batch = 100;
  std::unique_ptr<inference::Engine> engine;
  const logs::Status es = inference::Engine::create(model, options, &engine);
  EXPECT_TRUE(es.is_ok()) << es.message();
  if (!es.is_ok()) return {};
  const inference::ModelConfig& c = weights.config;
  const std::size_t n_obj = static_cast<std::size_t>(c.n_object_points);
  const std::size_t n_env = static_cast<std::size_t>(c.n_env_points);
  std::vector<float> out(count);
  std::vector<float> obj, env, params;
  for (std::size_t first = 0; first < count; first += 100) {
    const std::size_t n = std::min<std::size_t>(100, count - first);
    obj.clear(), env.clear(), params.clear();
    for (std::size_t i = first; i < first + n; ++i) {
      const std::vector<float>& xyz = inputs[i].xyz;
      obj.insert(obj.end(), xyz.begin(), xyz.begin() + 3 * n_obj);
      env.insert(env.end(), xyz.begin() + 3 * n_obj, xyz.begin() + 3 * (n_obj + n_env));
      params.insert(params.end(), inputs[i].q.begin(), inputs[i].q.end());
    }
    const logs::Status s = engine->score_samples(obj.data(), env.data(), params.data(),
                                                 static_cast<int>(n), out.data() + first);
    EXPECT_TRUE(s.is_ok()) << s.message();
  }
  return out;
}

inline float max_abs_difference(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  float m = 0;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    m = std::max(m, std::fabs(a[i] - b[i]));
  return m;
}

// The engine's fp32 paths this CPU can run (the bf16 paths have their own tolerance).
inline std::vector<inference::Isa> fp32_paths() {
  std::vector<inference::Isa> out;
  for (inference::Isa isa :
       {inference::Isa::kReference, inference::Isa::kAvx2, inference::Isa::kAvx512}) {
    if (inference::isa_available(isa)) out.push_back(isa);
  }
  return out;
}

}  // namespace pivot::train::testing
