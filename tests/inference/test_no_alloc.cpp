// set_scene and score allocate nothing after warm-up, on every path and with pool threads: global
// operator new is replaced in this binary to count every heap allocation on every thread.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "alloc_counter.hpp"
#include "pivot/inference/engine.hpp"
#include "scenes.hpp"

namespace pivot::inference {
namespace {

TEST(NoAllocation, CounterSeesAllocations) {
  // The guard itself works: a vector allocates and is counted.
  const long before = g_allocations.load();
  std::vector<int>* v = new std::vector<int>(100);
  delete v;
  EXPECT_GE(g_allocations.load() - before, 2);
}

// One instance per path; a path this CPU cannot run is skipped, saying so.
class NoAllocationOnPath : public ::testing::TestWithParam<Isa> {
 protected:
  void SetUp() override {
    if (!isa_available(GetParam()))
      GTEST_SKIP() << isa_name(GetParam()) << " is not available on this CPU";
  }
};

INSTANTIATE_TEST_SUITE_P(Isa, NoAllocationOnPath,
                         ::testing::Values(Isa::kReference, Isa::kAvx2, Isa::kAvx512,
                                           Isa::kAvx512Bf16, Isa::kAmx),
                         [](const ::testing::TestParamInfo<Isa>& i) {
                           return std::string(isa_name(i.param));
                         });

TEST_P(NoAllocationOnPath, SetSceneAndScoreAfterWarmUp) {
  const Isa isa = GetParam();
  ModelConfig c;
  c.dynamics_head = true;
  std::shared_ptr<const Model> model;
  ASSERT_TRUE(Model::create(random_weights(c, 3), &model).is_ok());
  const testing::TestScene a = testing::random_scene(256, 256, 1);
  const testing::TestScene b = testing::random_scene(256, 256, 2);
  const std::vector<float> q = testing::random_params(64, 12, 3);
  std::vector<float> p(64), l(64), d(3 * 64);
  std::vector<float> obj = a.object_xyz, env = a.env_xyz;
  obj.insert(obj.end(), b.object_xyz.begin(), b.object_xyz.end());
  env.insert(env.end(), b.env_xyz.begin(), b.env_xyz.end());
  std::unique_ptr<Engine> e;
  ASSERT_TRUE(Engine::create(model, {isa, 2, 64}, &e).is_ok());
  ASSERT_TRUE(e->set_scene(a.object_xyz.data(), 256, a.env_xyz.data(), 256).is_ok());
  ASSERT_TRUE(e->score(q.data(), 17, p.data(), l.data(), d.data()).is_ok());
  ASSERT_TRUE(
      e->score_samples(obj.data(), env.data(), q.data(), 2, p.data(), l.data(), d.data()).is_ok());
  const long before = g_allocations.load();
  for (const testing::TestScene* s : {&b, &a}) {
    ASSERT_TRUE(e->set_scene(s->object_xyz.data(), 256, s->env_xyz.data(), 256).is_ok());
    for (int n : {1, 9, 17}) {
      ASSERT_TRUE(e->score(q.data(), n, p.data(), l.data(), d.data()).is_ok());
    }
  }
  const long before_samples = g_allocations.load();
  ASSERT_TRUE(
      e->score_samples(obj.data(), env.data(), q.data(), 2, p.data(), l.data(), d.data()).is_ok());
  EXPECT_EQ(before_samples - before, 0) << isa_name(isa) << " set_scene and score";
  EXPECT_EQ(g_allocations.load() - before_samples, 0) << isa_name(isa) << " score_samples";
}

}  // namespace
}  // namespace pivot::inference
