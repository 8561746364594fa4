// The whole forward pass: the reference path against the literal contract network (scenes.hpp),
// every SIMD path against the reference path, the engine's sampling against the sampling
// functions, and results independent of thread count and of how a batch is split. Tests of a path
// this CPU lacks report themselves skipped.
#include <gtest/gtest.h>

#include "pivot/inference/engine.hpp"
#include "pivot/inference/sampling.hpp"
#include "scenes.hpp"

namespace pivot::inference {
namespace {

using testing::naive_forward;
using testing::random_params;
using testing::random_scene;
using testing::TestScene;

std::unique_ptr<Engine> make_engine(const WeightFile& w, Isa isa, int threads = 1,
                                    int max_batch = 256) {
  std::shared_ptr<const Model> model;
  const logs::Status st = Model::create(w, &model);
  EXPECT_TRUE(st.is_ok()) << st.message();
  std::unique_ptr<Engine> e;
  const logs::Status se = Engine::create(model, {isa, threads, max_batch}, &e);
  EXPECT_TRUE(se.is_ok()) << se.message();
  return e;
}

struct Outputs {
  std::vector<float> prob, logit, dyn;
};

Outputs run(Engine& e, const TestScene& s, const std::vector<float>& q, int n) {
  const ModelConfig& c = e.model().config();
  const logs::Status st =
      e.set_scene(s.object_xyz.data(), c.n_object_points, s.env_xyz.data(), c.n_env_points);
  EXPECT_TRUE(st.is_ok()) << st.message();
  Outputs o{std::vector<float>(n), std::vector<float>(n), {}};
  if (c.dynamics_head) o.dyn.resize(3 * n);
  const logs::Status ss =
      e.score(q.data(), n, o.prob.data(), o.logit.data(), c.dynamics_head ? o.dyn.data() : nullptr);
  EXPECT_TRUE(ss.is_ok()) << ss.message();
  return o;
}

bool is_bf16(Isa isa) { return isa == Isa::kAvx512Bf16 || isa == Isa::kAmx; }

// One instance per path; a path this CPU cannot run is skipped, saying so.
class EnginePath : public ::testing::TestWithParam<Isa> {
 protected:
  void SetUp() override {
    if (!isa_available(GetParam()))
      GTEST_SKIP() << isa_name(GetParam()) << " is not available on this CPU";
  }
};
class SimdEnginePath : public EnginePath {};

std::string path_name(const ::testing::TestParamInfo<Isa>& i) { return isa_name(i.param); }

INSTANTIATE_TEST_SUITE_P(Isa, EnginePath,
                         ::testing::Values(Isa::kReference, Isa::kAvx2, Isa::kAvx512,
                                           Isa::kAvx512Bf16, Isa::kAmx),
                         path_name);
INSTANTIATE_TEST_SUITE_P(Isa, SimdEnginePath,
                         ::testing::Values(Isa::kAvx2, Isa::kAvx512, Isa::kAvx512Bf16, Isa::kAmx),
                         path_name);

void expect_matches_literal(const WeightFile& w, const TestScene& s, int n, double tol) {
  const std::vector<float> q = random_params(n, w.config.param_dim, 77);
  const testing::NaiveResult truth = naive_forward(w, s, q, n);
  std::unique_ptr<Engine> e = make_engine(w, Isa::kReference);
  const Outputs o = run(*e, s, q, n);
  for (int i = 0; i < n; ++i) {
    EXPECT_NEAR(o.logit[i], truth.logit[i], tol * std::max(1.0, std::fabs(truth.logit[i])));
    EXPECT_NEAR(o.prob[i], 1.0 / (1.0 + std::exp(-truth.logit[i])), 1e-6);
  }
  for (std::size_t i = 0; i < truth.dynamics.size(); ++i) {
    EXPECT_NEAR(o.dyn[i], truth.dynamics[i], tol * std::max(1.0, std::fabs(truth.dynamics[i])));
  }
}

TEST(Engine, ReferenceMatchesTheLiteralNetworkSmallConfig) {
  ModelConfig c = testing::small_config();
  c.dynamics_head = true;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const WeightFile w = random_weights(c, seed);
    expect_matches_literal(w, random_scene(c.n_object_points, c.n_env_points, seed), 20, 2e-5);
  }
}

TEST(Engine, SingleLayerLevelsAndOddWidths) {
  // One-layer MLPs (the max-pool runs as its own kernel), widths off every vector width, a
  // param_dim other than 12: the reference against the literal network, every SIMD path against
  // the reference.
  ModelConfig c = testing::small_config();
  c.param_dim = 5;
  c.sa1.mlp = {19};
  c.sa2.mlp = {23};
  c.sa3_mlp = {37};
  c.head = {9};
  c.dynamics_head = true;
  const WeightFile w = random_weights(c, 12);
  const TestScene s = random_scene(c.n_object_points, c.n_env_points, 12);
  expect_matches_literal(w, s, 11, 2e-5);
  const std::vector<float> q = random_params(11, 5, 77);
  const Outputs r = run(*make_engine(w, Isa::kReference), s, q, 11);
  for (Isa isa : {Isa::kAvx2, Isa::kAvx512}) {
    if (!isa_available(isa)) continue;
    const Outputs o = run(*make_engine(w, isa, 2), s, q, 11);
    for (int i = 0; i < 11; ++i) {
      EXPECT_NEAR(o.logit[i], r.logit[i], 1e-5 * std::max(1.0f, std::fabs(r.logit[i])));
    }
  }
}

TEST(Engine, ReferenceMatchesTheLiteralNetworkDefaultConfig) {
  const WeightFile w = random_weights(ModelConfig{}, 5);
  expect_matches_literal(w, random_scene(256, 256, 5), 2, 2e-5);
}

TEST(Engine, SamplingIsTheContractsFunctions) {
  const WeightFile w = random_weights(ModelConfig{}, 2);
  std::unique_ptr<Engine> e = make_engine(w, Isa::kReference);
  const TestScene s = random_scene(256, 256, 9);
  ASSERT_TRUE(e->set_scene(s.object_xyz.data(), 256, s.env_xyz.data(), 256).is_ok());
  std::vector<float> xyz = s.object_xyz;
  xyz.insert(xyz.end(), s.env_xyz.begin(), s.env_xyz.end());
  std::vector<int> c1(128), nb1(128 * 32), c2(32), nb2(32 * 32);
  farthest_point_sample(xyz.data(), 512, 128, c1.data());
  ball_query(xyz.data(), 512, c1.data(), 128, 0.08f, 32, nb1.data());
  std::vector<float> xyz2;
  for (int i : c1) xyz2.insert(xyz2.end(), &xyz[3 * i], &xyz[3 * i] + 3);
  farthest_point_sample(xyz2.data(), 128, 32, c2.data());
  ball_query(xyz2.data(), 128, c2.data(), 32, 0.20f, 32, nb2.data());
  EXPECT_TRUE(std::equal(c1.begin(), c1.end(), e->sa1_centroids().begin()));
  EXPECT_TRUE(std::equal(nb1.begin(), nb1.end(), e->sa1_neighbours().begin()));
  EXPECT_TRUE(std::equal(c2.begin(), c2.end(), e->sa2_centroids().begin()));
  EXPECT_TRUE(std::equal(nb2.begin(), nb2.end(), e->sa2_neighbours().begin()));
  // The scene exercises both object and environment neighbours and padded neighbourhoods.
  int env = 0, padded = 0;
  for (int i = 0; i < 128 * 32; ++i) env += nb1[i] >= 256;
  for (int i = 0; i < 128; ++i) padded += nb1[i * 32 + 31] == nb1[i * 32];
  EXPECT_GT(env, 100);
  EXPECT_GT(padded, 5);
}

TEST_P(SimdEnginePath, MatchesTheReference) {
  const Isa isa = GetParam();
  ModelConfig c;
  c.dynamics_head = true;
  const WeightFile w = random_weights(c, 8);
  const TestScene s = random_scene(256, 256, 8);
  const int n = 40;
  const std::vector<float> q = random_params(n, 12, 99);
  std::unique_ptr<Engine> ref = make_engine(w, Isa::kReference);
  const Outputs r = run(*ref, s, q, n);
  // The random model and scene give probabilities away from 0 and 1 (a meaningful comparison).
  int mid = 0;
  for (float p : r.prob) mid += p > 0.02f && p < 0.98f;
  EXPECT_GT(mid, n / 2);
  std::unique_ptr<Engine> e = make_engine(w, isa, 2);
  ASSERT_EQ(e->isa(), isa);
  const Outputs o = run(*e, s, q, n);
  const bool bf16 = is_bf16(isa);
  int agree = 0;
  for (int i = 0; i < n; ++i) {
    if (bf16) {
      EXPECT_NEAR(o.prob[i], r.prob[i], 1e-2) << isa_name(isa) << " sample " << i;
    } else {
      EXPECT_NEAR(o.prob[i], r.prob[i], 1e-6) << isa_name(isa) << " sample " << i;
      EXPECT_NEAR(o.logit[i], r.logit[i], 1e-5 * std::max(1.0f, std::fabs(r.logit[i])));
      for (int d = 0; d < 3; ++d) {
        EXPECT_NEAR(o.dyn[3 * i + d], r.dyn[3 * i + d],
                    1e-5 * std::max(1.0f, std::fabs(r.dyn[3 * i + d])));
      }
    }
    agree += (o.prob[i] >= 0.5f) == (r.prob[i] >= 0.5f);
  }
  if (bf16) {
    EXPECT_GE(agree, n - 1) << "bf16 decisions";
  }
}

TEST_P(EnginePath, ResultsIndependentOfThreadsAndBatchSplit) {
  const Isa isa = GetParam();
  const WeightFile w = random_weights(ModelConfig{}, 4);
  const TestScene s = random_scene(256, 256, 4);
  const int n = 37;
  const std::vector<float> q = random_params(n, 12, 5);
  const Outputs one = run(*make_engine(w, isa, 1), s, q, n);
  for (int threads : {2, 3}) {
    const Outputs many = run(*make_engine(w, isa, threads), s, q, n);
    EXPECT_EQ(many.prob, one.prob) << isa_name(isa) << " threads " << threads;
    EXPECT_EQ(many.logit, one.logit) << isa_name(isa) << " threads " << threads;
  }
  // One at a time, on an engine that saw another scene in between.
  std::unique_ptr<Engine> e = make_engine(w, isa, 2);
  const TestScene other = random_scene(256, 256, 40);
  (void)run(*e, other, q, 3);
  ASSERT_TRUE(e->set_scene(s.object_xyz.data(), 256, s.env_xyz.data(), 256).is_ok());
  for (int i = 0; i < n; ++i) {
    float p = 0, l = 0;
    ASSERT_TRUE(e->score(q.data() + 12 * i, 1, &p, &l).is_ok());
    EXPECT_EQ(p, one.prob[i]) << isa_name(isa) << " sample " << i;
    EXPECT_EQ(l, one.logit[i]) << isa_name(isa) << " sample " << i;
  }
}

TEST_P(EnginePath, ScoreSamplesEqualsOneSceneAtATime) {
  const Isa isa = GetParam();
  const WeightFile w = random_weights(ModelConfig{}, 6);
  const int n = 19;  // two threads, blocks of 8 and a partial block each
  std::vector<float> obj, env;
  std::vector<TestScene> scenes;
  for (int i = 0; i < n; ++i) {
    scenes.push_back(random_scene(256, 256, 60 + i));
    obj.insert(obj.end(), scenes.back().object_xyz.begin(), scenes.back().object_xyz.end());
    env.insert(env.end(), scenes.back().env_xyz.begin(), scenes.back().env_xyz.end());
  }
  const std::vector<float> q = random_params(n, 12, 61);
  std::unique_ptr<Engine> e = make_engine(w, isa, 2, 32);
  std::vector<float> p(n), l(n);
  ASSERT_TRUE(e->score_samples(obj.data(), env.data(), q.data(), n, p.data(), l.data()).is_ok());
  for (int i = 0; i < n; ++i) {
    const std::vector<float> qi(q.begin() + 12 * i, q.begin() + 12 * i + 12);
    const Outputs one = run(*e, scenes[i], qi, 1);
    EXPECT_EQ(p[i], one.prob[0]) << isa_name(isa) << " sample " << i;
    EXPECT_EQ(l[i], one.logit[0]) << isa_name(isa) << " sample " << i;
  }
}

TEST(Engine, CentreScene) {
  std::vector<float> obj = {1, 2, 3, 3, 2, 1}, env = {0, 0, 0};
  float c[3];
  centre_scene(obj.data(), 2, env.data(), 1, c);
  EXPECT_EQ(std::vector<float>(c, c + 3), (std::vector<float>{2, 2, 2}));
  EXPECT_EQ(obj, (std::vector<float>{-1, 0, 1, 1, 0, -1}));
  EXPECT_EQ(env, (std::vector<float>{-2, -2, -2}));
}

}  // namespace
}  // namespace pivot::inference
