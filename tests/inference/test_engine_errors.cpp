// Bad input to the engine: clear errors, nothing crashes, and the engine stays usable.
#include <gtest/gtest.h>

#include <cstdlib>

#include "pivot/inference/engine.hpp"
#include "scenes.hpp"

namespace pivot::inference {
namespace {

class EngineErrors : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(Model::create(random_weights(ModelConfig{}, 1), &model_).is_ok());
    ASSERT_TRUE(Engine::create(model_, {Isa::kReference, 1, 16}, &engine_).is_ok());
    scene_ = testing::random_scene(256, 256, 1);
  }
  std::shared_ptr<const Model> model_;
  std::unique_ptr<Engine> engine_;
  testing::TestScene scene_;
};

TEST_F(EngineErrors, WrongPointCounts) {
  EXPECT_EQ(engine_->set_scene(nullptr, 0, scene_.env_xyz.data(), 256).message(),
            "expected 256 object points, got 0");
  EXPECT_EQ(engine_->set_scene(scene_.object_xyz.data(), 256, scene_.env_xyz.data(), 255).message(),
            "expected 256 env points, got 255");
}

TEST_F(EngineErrors, NonFinitePoints) {
  std::vector<float> obj = scene_.object_xyz, env = scene_.env_xyz;
  obj[3 * 7 + 1] = NAN;
  EXPECT_EQ(engine_->set_scene(obj.data(), 256, env.data(), 256).message(),
            "object point 7 is not finite (y = nan)");
  obj = scene_.object_xyz;
  env[3 * 200 + 2] = -INFINITY;
  EXPECT_EQ(engine_->set_scene(obj.data(), 256, env.data(), 256).message(),
            "env point 200 is not finite (z = -inf)");
  // A failed set_scene leaves no scene: scoring says so.
  float p;
  const std::vector<float> q(12, 0.0f);
  EXPECT_EQ(engine_->score(q.data(), 1, &p).message(),
            "score: no scene set (call set_scene first)");
}

TEST_F(EngineErrors, BadParameters) {
  ASSERT_TRUE(
      engine_->set_scene(scene_.object_xyz.data(), 256, scene_.env_xyz.data(), 256).is_ok());
  std::vector<float> q = testing::random_params(17, 12, 3), p(17);
  EXPECT_EQ(engine_->score(q.data(), 17, p.data()).message(),
            "score: 17 parameters exceed the configured maximum batch of 16");
  q[12 * 4 + 9] = NAN;
  EXPECT_EQ(engine_->score(q.data(), 16, p.data()).message(),
            "score: parameter 4 value 9 is not finite");
  EXPECT_EQ(engine_->score(q.data(), -1, p.data()).message(), "score: negative parameter count -1");
  float dyn[3];
  EXPECT_EQ(engine_->score(q.data(), 1, p.data(), nullptr, dyn).message(),
            "score: dynamics requested but the model has no dynamics head");
  EXPECT_TRUE(engine_->score(q.data(), 0, p.data()).is_ok());
  // Still usable after the errors.
  EXPECT_TRUE(engine_->score(q.data(), 4, p.data()).is_ok());
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(p[i] >= 0.0f && p[i] <= 1.0f);
}

TEST_F(EngineErrors, BadSamples) {
  std::vector<float> obj = scene_.object_xyz, env = scene_.env_xyz;
  obj.insert(obj.end(), scene_.object_xyz.begin(), scene_.object_xyz.end());
  env.insert(env.end(), scene_.env_xyz.begin(), scene_.env_xyz.end());
  env[256 * 3 + 3 * 9] = INFINITY;
  const std::vector<float> q(24, 0.0f);
  float p[2];
  EXPECT_EQ(engine_->score_samples(obj.data(), env.data(), q.data(), 2, p).message(),
            "score_samples: sample 1: env point 9 is not finite (x = inf)");
  EXPECT_EQ(engine_->score_samples(obj.data(), env.data(), q.data(), 17, p).message(),
            "score: 17 parameters exceed the configured maximum batch of 16");
  EXPECT_TRUE(engine_->score_samples(obj.data(), env.data(), q.data(), 1, p).is_ok());
}

TEST_F(EngineErrors, BadOptionsAndUnavailablePaths) {
  std::unique_ptr<Engine> e;
  EXPECT_EQ(Engine::create(model_, {Isa::kReference, 0, 16}, &e).message(),
            "threads = 0 is not in 1..64");
  EXPECT_EQ(Engine::create(model_, {Isa::kReference, 1, 0}, &e).message(),
            "max_batch = 0 must be >= 1");
  for (Isa isa : {Isa::kAvx2, Isa::kAvx512, Isa::kAvx512Bf16, Isa::kAmx}) {
    if (isa_available(isa)) continue;
    const std::string msg = Engine::create(model_, {isa, 1, 16}, &e).message();
    EXPECT_EQ(msg.rfind(std::string("inference ISA ") + isa_name(isa) +
                            " is not available on this CPU (available: ref",
                        0),
              0u)
        << msg;
  }
  Isa parsed;
  EXPECT_EQ(parse_isa("sse", &parsed).message(),
            "unknown inference ISA \"sse\" (use auto, ref, avx2, avx512, avx512bf16 or amx)");
  EXPECT_TRUE(parse_isa("avx512bf16", &parsed).is_ok());
  EXPECT_EQ(parsed, Isa::kAvx512Bf16);
}

TEST_F(EngineErrors, EnvironmentOverride) {
  std::unique_ptr<Engine> e;
  setenv("PIVOT_INFERENCE_ISA", "ref", 1);
  ASSERT_TRUE(Engine::create(model_, {Isa::kAuto, 1, 4}, &e).is_ok());
  EXPECT_EQ(e->isa(), Isa::kReference);
  // An explicit option wins over the variable.
  if (isa_available(Isa::kAvx2)) {
    ASSERT_TRUE(Engine::create(model_, {Isa::kAvx2, 1, 4}, &e).is_ok());
    EXPECT_EQ(e->isa(), Isa::kAvx2);
  }
  // The bf16 paths only when forced: by the variable, as here, or by the options.
  if (isa_available(Isa::kAvx512Bf16)) {
    setenv("PIVOT_INFERENCE_ISA", "avx512bf16", 1);
    ASSERT_TRUE(Engine::create(model_, {Isa::kAuto, 1, 4}, &e).is_ok());
    EXPECT_EQ(e->isa(), Isa::kAvx512Bf16);
  }
  setenv("PIVOT_INFERENCE_ISA", "avx9", 1);
  EXPECT_EQ(Engine::create(model_, {Isa::kAuto, 1, 4}, &e).message(),
            "PIVOT_INFERENCE_ISA: unknown inference ISA \"avx9\" (use auto, ref, avx2, avx512, "
            "avx512bf16 or amx)");
  unsetenv("PIVOT_INFERENCE_ISA");
  ASSERT_TRUE(Engine::create(model_, {Isa::kAuto, 1, 4}, &e).is_ok());
  EXPECT_EQ(e->isa(), best_isa());
  // Auto picks an fp32 path: the best this CPU has.
  const Isa want = isa_available(Isa::kAvx512) ? Isa::kAvx512
                   : isa_available(Isa::kAvx2) ? Isa::kAvx2
                                               : Isa::kReference;
  EXPECT_EQ(best_isa(), want);
}

}  // namespace
}  // namespace pivot::inference
