// The torch network against its exported file: batch-norm folding preserves the eval-mode forward,
// and the engine (every fp32 path) loading the exported file gives torch's probabilities within
// 1e-5 on the same inputs and the same sampled and grouped indices (default widths, random
// weights).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "parity_util.hpp"
#include "pivot/inference/sampling.hpp"

namespace pivot::train {
namespace {

using testing::engine_probabilities;
using testing::fp32_paths;
using testing::max_abs_difference;
using testing::prepared_inputs;
using testing::torch_probabilities;

std::vector<float> to_vector(const torch::Tensor& t) {
  const torch::Tensor c = t.contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

inference::ModelConfig small_config(bool dynamics) {
  inference::ModelConfig c;
  c.sa1 = {64, 0.08f, 16, {32, 32, 64}};
  c.sa2 = {16, 0.20f, 16, {64, 64, 128}};
  c.sa3_mlp = {128, 128, 256};
  c.head = {128, 64};
  c.dynamics_head = dynamics;
  return c;
}

TEST(TorchModel, FoldedBatchNormMatchesTheUnfoldedEvalForward) {
  torch::manual_seed(11);
  PointNet net(small_config(true));
  const std::vector<NetInput> inputs = prepared_inputs(net->config, 64, 13);
  const BatchTensors batch = make_batch(inputs, 0, inputs.size(), net->config);
  net->randomize(12, batch);
  torch::NoGradGuard no_grad;
  const NetOutput unfolded = net->forward(batch);
  const inference::WeightFile w = export_weights(net, "fold test");
  ASSERT_TRUE(inference::validate_weights(w).is_ok()) << inference::validate_weights(w).message();
  torch::Tensor folded_delta;
  const torch::Tensor folded = folded_forward(w, batch, &folded_delta);
  const std::vector<float> a = to_vector(unfolded.logit), b = to_vector(folded);
  // The logits vary across samples (so agreement is not trivial) and agree to fp32 rounding.
  const auto [lo, hi] = std::minmax_element(a.begin(), a.end());
  EXPECT_GT(*hi - *lo, 0.1f);
  EXPECT_LT(max_abs_difference(a, b), 1e-4f * std::max(1.0f, std::fabs(*hi)));
  EXPECT_LT(max_abs_difference(to_vector(torch::sigmoid(unfolded.logit)),
                               to_vector(torch::sigmoid(folded))),
            1e-5f);
  EXPECT_LT(max_abs_difference(to_vector(unfolded.reached_delta), to_vector(folded_delta)), 1e-4f);
  // Folding changed the weights (the statistics are not the identity), so the check has teeth.
  const torch::Tensor raw = net->sa1->linears[0]->weight;
  const inference::Tensor* f = w.find("sa1.0.weight");
  ASSERT_NE(f, nullptr);
  EXPECT_GT(max_abs_difference(to_vector(raw), f->data), 0.01f);
  // The training-mode forward differs (batch statistics, dropout): eval mode is what is exported.
  net->train();
  EXPECT_GT(max_abs_difference(to_vector(net->forward(batch).logit), a), 1e-3f);
}

TEST(TorchModel, ExportedFileHasTheContractsNamesAndShapes) {
  torch::manual_seed(1);
  PointNet net(inference::ModelConfig{});
  const inference::WeightFile w = export_weights(net, "names");
  const std::vector<inference::Tensor> want = inference::expected_tensors(w.config);
  ASSERT_EQ(w.tensors.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) {
    EXPECT_EQ(w.tensors[i].name, want[i].name);
    EXPECT_EQ(w.tensors[i].shape, want[i].shape) << want[i].name;
  }
  // The file round-trips through the engine's writer and reader bit for bit.
  const std::string dir = std::string(PIVOT_TEST_SCRATCH_DIR) + "/train";
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(inference::save_weights(w, dir + "/names.pvw").is_ok());
  inference::WeightFile back;
  ASSERT_TRUE(inference::load_weights(dir + "/names.pvw", &back).is_ok());
  EXPECT_EQ(back.config.version, "names");
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_EQ(back.tensors[i].data, w.tensors[i].data);
}

// Randomizes net on its own inputs, exports it through a file and reads it back into *w; returns
// torch's probabilities on the 1,000 inputs (checked to vary enough for a parity test).
std::vector<float> export_random(PointNet& net, std::uint64_t seed, const std::string& name,
                                 std::vector<NetInput>* inputs, inference::WeightFile* w) {
  *inputs = prepared_inputs(net->config, 1000, seed + 1);
  net->randomize(seed, make_batch(*inputs, 900, 100, net->config));
  std::vector<float> reference = torch_probabilities(net, *inputs);
  const auto [lo, hi] = std::minmax_element(reference.begin(), reference.end());
  EXPECT_GT(*hi - *lo, 0.05f) << "probabilities barely vary; the comparison would be weak";
  const std::string path = std::string(PIVOT_TEST_SCRATCH_DIR) + "/train/" + name + ".pvw";
  std::filesystem::create_directories(std::filesystem::path(path).parent_path());
  EXPECT_TRUE(inference::save_weights(export_weights(net, name), path).is_ok());
  EXPECT_TRUE(inference::load_weights(path, w).is_ok());
  return reference;
}

// Every fp32 path of the engine within 1e-5 of torch; the scalar reference on the first n_ref.
void expect_fp32_parity(const inference::WeightFile& w, const std::vector<NetInput>& inputs,
                        const std::vector<float>& reference, std::size_t n_ref) {
  for (inference::Isa isa : fp32_paths()) {
    const std::size_t n = isa == inference::Isa::kReference ? n_ref : inputs.size();
    const std::vector<float> got = engine_probabilities(w, isa, inputs, n);
    const std::vector<float> want(reference.begin(), reference.begin() + static_cast<long>(n));
    EXPECT_LT(max_abs_difference(got, want), 1e-5f) << inference::isa_name(isa);
  }
}

TEST(TorchModel, EngineMatchesTorchOnRandomWeightsAtDefaultWidths) {
  torch::manual_seed(21);
  PointNet net(inference::ModelConfig{});
  std::vector<NetInput> inputs;
  inference::WeightFile w;
  const std::vector<float> reference = export_random(net, 22, "random_default", &inputs, &w);
  ASSERT_FALSE(HasFailure()) << "the export through a file failed";
  // The scalar reference path is slow at default widths: it checks the first 20.
  expect_fp32_parity(w, inputs, reference, 20);
}

// contact_relative: each object point's q carries the contact point relative to that point. The
// engine folds the point's share into SA1's per-scene part; torch subtracts it from the input.
TEST(TorchModel, EngineMatchesTorchWithTheContactRelativeToEachPoint) {
  torch::manual_seed(31);
  inference::ModelConfig config = small_config(true);
  config.contact_relative = true;
  PointNet net(config);
  std::vector<NetInput> inputs;
  inference::WeightFile w;
  const std::vector<float> reference = export_random(net, 32, "random_relative", &inputs, &w);
  ASSERT_FALSE(HasFailure()) << "the export through a file failed";
  ASSERT_TRUE(w.config.contact_relative) << "the flag travels in the weight file";
  expect_fp32_parity(w, inputs, reference, 200);
  // One scene and many parameters (the scene's part computed once) equals sample by sample.
  {
    std::shared_ptr<const inference::Model> model;
    ASSERT_TRUE(inference::Model::create(w, &model).is_ok());
    std::unique_ptr<inference::Engine> engine;
    ASSERT_TRUE(inference::Engine::create(model, {}, &engine).is_ok());
    const std::vector<float>& xyz = inputs[0].xyz;
    const int n_obj = config.n_object_points, n_env = config.n_env_points;
    std::vector<float> params, obj, env;
    for (int i = 0; i < 16; ++i) {
      params.insert(params.end(), inputs[static_cast<std::size_t>(i)].q.begin(),
                    inputs[static_cast<std::size_t>(i)].q.end());
      obj.insert(obj.end(), xyz.begin(), xyz.begin() + 3 * n_obj);
      env.insert(env.end(), xyz.begin() + 3 * n_obj, xyz.begin() + 3 * (n_obj + n_env));
    }
    std::vector<float> batched(16), single(16);
    ASSERT_TRUE(engine->set_scene(xyz.data(), n_obj, xyz.data() + 3 * n_obj, n_env).is_ok());
    ASSERT_TRUE(engine->score(params.data(), 16, batched.data()).is_ok());
    ASSERT_TRUE(
        engine->score_samples(obj.data(), env.data(), params.data(), 16, single.data()).is_ok());
    EXPECT_EQ(batched, single);
  }
  // The same weights read as centroid-relative give other probabilities: the flag is used.
  w.config.contact_relative = false;
  const std::vector<float> ignored = engine_probabilities(w, inference::Isa::kAuto, inputs, 200);
  EXPECT_GT(
      max_abs_difference(ignored, std::vector<float>(reference.begin(), reference.begin() + 200)),
      1e-3f);
}

TEST(TorchModel, EngineGroupsExactlyAsTheTrainer) {
  const inference::ModelConfig config;
  const std::vector<NetInput> inputs = prepared_inputs(config, 3, 31);
  std::shared_ptr<const inference::Model> model;
  ASSERT_TRUE(inference::Model::create(inference::random_weights(config, 1), &model).is_ok());
  std::unique_ptr<inference::Engine> engine;
  ASSERT_TRUE(inference::Engine::create(model, {}, &engine).is_ok());
  for (const NetInput& in : inputs) {
    ASSERT_TRUE(engine->set_scene(in.xyz.data(), 256, in.xyz.data() + 3 * 256, 256).is_ok());
    auto same = [](std::span<const int> a, const std::vector<int>& b) {
      return std::vector<int>(a.begin(), a.end()) == b;
    };
    EXPECT_TRUE(same(engine->sa1_centroids(), in.sa1_centroids));
    EXPECT_TRUE(same(engine->sa1_neighbours(), in.sa1_groups));
    EXPECT_TRUE(same(engine->sa2_centroids(), in.sa2_centroids));
    EXPECT_TRUE(same(engine->sa2_neighbours(), in.sa2_groups));
  }
}

}  // namespace
}  // namespace pivot::train
